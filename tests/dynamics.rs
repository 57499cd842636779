//! Dynamics identities on seeded random states, every preset, in air and in water; buoyancy against
//! analytic cases; the thesis's eq. 7.14.

mod support;

use std::f64::consts::FRAC_PI_2;

use bravo7::dynamics::{
    aba, aba_with_wrenches, coriolis_matrix, energy, gravity_torque, mass_matrix, nonlinear_effects, rnea, rnea_with_wrenches,
};
use bravo7::jacobian::tool_acceleration_bias;
use bravo7::jacobian::tool_jacobian;
use bravo7::model::Inertia;
use bravo7::model::{Hydrodynamics, Medium, Payload};
use bravo7::random::Rng;
use bravo7::{Data, JacobianFrame, Model};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};
use support::random_q;

const STATES: usize = 1000;

/// Every preset and the unusual models (a URDF with a general placement and a prismatic joint, 10
/// joints) in air, in fresh water with a 0.5 kg payload, and in sea water with a current.
fn scenarios() -> Vec<(String, Model)> {
    let mut out = Vec::new();
    for model in support::presets().into_iter().chain(support::unusual_models()) {
        let name = model.name().to_string();
        out.push((format!("{name} in air"), model.clone()));
        let mut wet = model.clone();
        wet = wet.with_medium(Medium::fresh_water()).unwrap();
        wet = wet
            .with_payload(Some(Payload {
                inertia: Inertia::new(0.5, Vector3::new(0.02, 0.0, 0.03), Matrix3::from_diagonal(&Vector3::new(1e-3, 2e-3, 1.5e-3))),
                volume: 4e-4,
                center_of_buoyancy: Vector3::new(0.02, 0.0, 0.02),
            }))
            .unwrap();
        out.push((format!("{name} in fresh water with payload"), wet.clone()));
        let mut current = wet;
        current = current.with_medium(Medium { current: Vector3::new(0.3, -0.2, 0.05), ..Medium::sea_water() }).unwrap();
        out.push((format!("{name} in sea water with current"), current));
    }
    out
}

fn random_state(model: &Model, rng: &mut Rng) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let q = random_q(model, rng);
    let v: Vec<f64> = (0..model.dof()).map(|_| rng.uniform(-1.5, 1.5)).collect();
    let a: Vec<f64> = (0..model.dof()).map(|_| rng.uniform(-5.0, 5.0)).collect();
    (q, v, a)
}

fn rel(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1.0)
}

#[test]
fn aba_inverts_rnea_and_repeated_calls_are_identical() {
    let mut rng = Rng::new(31);
    for (name, model) in scenarios() {
        let mut data = Data::new(&model);
        let mut worst: f64 = 0.0;
        for _ in 0..STATES {
            let (q, v, a) = random_state(&model, &mut rng);
            let tau = rnea(&model, &mut data, &q, &v, &a).unwrap().clone();
            assert_eq!(&tau, rnea(&model, &mut data, &q, &v, &a).unwrap());
            let qdd = aba(&model, &mut data, &q, &v, tau.as_slice()).unwrap().clone();
            assert_eq!(&qdd, aba(&model, &mut data, &q, &v, tau.as_slice()).unwrap());
            worst = worst.max(rel(&qdd, &DVector::from_column_slice(&a)));
        }
        assert!(worst < 1e-9, "{name}: max relative |aba(rnea(a)) − a| = {worst:e}");
    }
}

#[test]
fn mass_matrix_columns_are_rnea_differences_and_it_is_symmetric_positive_definite() {
    let mut rng = Rng::new(32);
    for (name, model) in scenarios() {
        let n = model.dof();
        let mut data = Data::new(&model);
        let zero = vec![0.0; n];
        for _ in 0..STATES {
            let (q, _, _) = random_state(&model, &mut rng);
            let m = mass_matrix(&model, &mut data, &q).unwrap().clone();
            assert_eq!(&m, mass_matrix(&model, &mut data, &q).unwrap());
            let base = rnea(&model, &mut data, &q, &zero, &zero).unwrap().clone();
            for i in 0..n {
                let mut e = zero.clone();
                e[i] = 1.0;
                let col = rnea(&model, &mut data, &q, &zero, &e).unwrap() - &base;
                assert!((m.column(i) - &col).amax() < 1e-10 * m.amax(), "{name}: column {i}");
            }
            assert!((&m - m.transpose()).amax() == 0.0, "{name}: M not exactly symmetric");
            assert!(m.clone().cholesky().is_some(), "{name}: M not positive definite");
        }
    }
}

/// Friction and drag off (added mass kept), no current: the conservative part of each scenario.
fn conservative(model: &Model) -> Model {
    let mut m = model.clone();
    m = m.with_friction_enabled(false).unwrap();
    let medium = Medium { current: Vector3::zeros(), ..model.environment().medium };
    m = m.with_medium(medium).unwrap();
    for i in 0..m.bodies().len() {
        if let Some(h) = m.bodies()[i].hydrodynamics {
            m = m.with_hydrodynamics(i, Some(Hydrodynamics { drag_normal: 0.0, drag_axial: 0.0, drag_linear: 0.0, ..h })).unwrap();
        }
    }
    m
}

#[test]
fn coriolis_matrix_gives_the_velocity_torques_and_mdot_minus_2c_is_skew() {
    let mut rng = Rng::new(33);
    let h = 1e-6;
    for (name, model) in scenarios() {
        let model = conservative(&model);
        let n = model.dof();
        let mut data = Data::new(&model);
        let zero = vec![0.0; n];
        for _ in 0..STATES / 4 {
            let (q, v, _) = random_state(&model, &mut rng);
            let c = coriolis_matrix(&model, &mut data, &q, &v).unwrap().clone();
            let cv = &c * DVector::from_column_slice(&v);
            let nle = nonlinear_effects(&model, &mut data, &q, &v).unwrap().clone();
            let velocity_torque = nle - rnea(&model, &mut data, &q, &zero, &zero).unwrap();
            assert!(rel(&cv, &velocity_torque) < 1e-10, "{name}: C v vs rnea(q, v, 0) − g");
            let qp: Vec<f64> = q.iter().zip(&v).map(|(x, y)| x + h * y).collect();
            let qm: Vec<f64> = q.iter().zip(&v).map(|(x, y)| x - h * y).collect();
            let mp = mass_matrix(&model, &mut data, &qp).unwrap().clone();
            let mdot = (mp - mass_matrix(&model, &mut data, &qm).unwrap()) / (2.0 * h);
            let n_mat: DMatrix<f64> = &mdot - &c * 2.0;
            let skew = (&n_mat + n_mat.transpose()).amax();
            assert!(skew < 1e-6 * mdot.amax().max(1.0), "{name}: |N + Nᵀ| = {skew:e}");
        }
    }
}

#[test]
fn power_balance_of_the_conservative_dynamics() {
    // dE/dt along (q + t v, v + t a) equals vᵀ τ with τ = rnea(q, v, a).
    let mut rng = Rng::new(34);
    let h = 1e-6;
    for (name, model) in scenarios() {
        let model = conservative(&model);
        let mut data = Data::new(&model);
        for _ in 0..STATES / 4 {
            let (q, v, a) = random_state(&model, &mut rng);
            let tau = rnea(&model, &mut data, &q, &v, &a).unwrap().clone();
            let shift = |s: f64| -> (Vec<f64>, Vec<f64>) {
                (q.iter().zip(&v).map(|(x, y)| x + s * y).collect(), v.iter().zip(&a).map(|(x, y)| x + s * y).collect())
            };
            let (qp, vp) = shift(h);
            let (qm, vm) = shift(-h);
            let de =
                (energy(&model, &mut data, &qp, &vp).unwrap().total() - energy(&model, &mut data, &qm, &vm).unwrap().total()) / (2.0 * h);
            let power = DVector::from_column_slice(&v).dot(&tau);
            assert!((de - power).abs() < 1e-6 * power.abs().max(1.0), "{name}: dE/dt {de} vs vᵀτ {power}");
        }
    }
}

#[test]
fn gravity_torque_is_rnea_at_rest_and_the_gradient_of_the_potential() {
    let mut rng = Rng::new(35);
    let h = 1e-6;
    for (name, model) in scenarios() {
        let still = conservative(&model);
        let n = model.dof();
        let mut data = Data::new(&still);
        let zero = vec![0.0; n];
        for _ in 0..STATES / 4 {
            let (q, _, _) = random_state(&still, &mut rng);
            let g = gravity_torque(&still, &mut data, &q).unwrap().clone();
            assert!(rel(&g, rnea(&still, &mut data, &q, &zero, &zero).unwrap()) < 1e-12, "{name}");
            for i in 0..n {
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[i] += h;
                qm[i] -= h;
                let dv = (energy(&still, &mut data, &qp, &zero).unwrap().potential
                    - energy(&still, &mut data, &qm, &zero).unwrap().potential)
                    / (2.0 * h);
                assert!((dv - g[i]).abs() < 1e-6 * g.amax().max(1.0), "{name}: ∂V/∂q{i} {dv} vs g {}", g[i]);
            }
        }
    }
}

#[test]
fn tool_acceleration_bias_is_the_derivative_of_the_jacobian_along_the_motion() {
    let mut rng = Rng::new(36);
    let h = 1e-6;
    for model in support::presets().into_iter().chain(support::unusual_models()) {
        let mut data = Data::new(&model);
        for _ in 0..200 {
            let (q, v, _) = random_state(&model, &mut rng);
            let bias = tool_acceleration_bias(&model, &mut data, &q, &v).unwrap();
            let vv = DVector::from_column_slice(&v);
            let qp: Vec<f64> = q.iter().zip(&v).map(|(x, y)| x + h * y).collect();
            let qm: Vec<f64> = q.iter().zip(&v).map(|(x, y)| x - h * y).collect();
            let jp = tool_jacobian(&model, &mut data, &qp, JacobianFrame::World).unwrap() * &vv;
            let jm = tool_jacobian(&model, &mut data, &qm, JacobianFrame::World).unwrap() * &vv;
            let fd = (jp - jm) / (2.0 * h);
            assert!((Vector6::from_iterator(fd.iter().copied()) - bias).amax() < 1e-6, "{}", model.name());
        }
    }
}

#[test]
fn external_wrenches_enter_through_the_jacobian_transpose() {
    let mut rng = Rng::new(37);
    for (name, model) in scenarios() {
        let n = model.dof();
        let mut data = Data::new(&model);
        for _ in 0..100 {
            let (q, v, a) = random_state(&model, &mut rng);
            let w = Vector6::from_fn(|_, _| rng.uniform(-20.0, 20.0));
            let mut fext = vec![Vector6::zeros(); n + 1];
            fext[n] = w;
            let with = rnea_with_wrenches(&model, &mut data, &q, &v, &a, &fext).unwrap().clone();
            let without = rnea(&model, &mut data, &q, &v, &a).unwrap().clone();
            let j = tool_jacobian(&model, &mut data, &q, JacobianFrame::World).unwrap().clone();
            let expected = &without - j.transpose() * DVector::from_column_slice(w.as_slice());
            assert!(rel(&with, &expected) < 1e-10, "{name}");
            // ABA with the same wrenches inverts it.
            let qdd = aba_with_wrenches(&model, &mut data, &q, &v, with.as_slice(), &fext).unwrap().clone();
            assert!(rel(&qdd, &DVector::from_column_slice(&a)) < 1e-9, "{name}");
            // A wrench on the last link is the same wrench moved to the tool origin.
            let tool_origin = data.tool_pose().translation.vector;
            let link = data.frame_pose(&model, bravo7::Frame::Link(n - 1)).translation.vector;
            let force = Vector3::new(w[0], w[1], w[2]);
            let moment_at_link = Vector3::new(w[3], w[4], w[5]) + (tool_origin - link).cross(&force);
            let mut on_link = vec![Vector6::zeros(); n + 1];
            on_link[n - 1] = Vector6::new(force.x, force.y, force.z, moment_at_link.x, moment_at_link.y, moment_at_link.z);
            assert!(rel(rnea_with_wrenches(&model, &mut data, &q, &v, &a, &on_link).unwrap(), &with) < 1e-10);
        }
    }
}

/// A copy of `model` whose bodies have their centres of buoyancy on their COMs and the given volumes.
fn with_buoyancy(model: &Model, volume: impl Fn(f64) -> f64, mass_scale: impl Fn(&bravo7::model::Body) -> f64) -> Model {
    use bravo7::model::dh::DhTable;
    let table: &DhTable = model.dh_table().unwrap();
    let mut b = table.builder().unwrap();
    for body in model.bodies() {
        let mut body = body.clone();
        body.inertia.mass *= mass_scale(&body);
        body.volume = volume(body.inertia.mass);
        body.center_of_buoyancy = body.inertia.com;
        body.hydrodynamics = None;
        b = b.body(body);
    }
    b.build().unwrap()
}

#[test]
fn buoyancy_matches_analytic_cases() {
    let rho = 1000.0;
    let mut rng = Rng::new(38);
    for model in [bravo7::model::presets::bravo7().unwrap(), bravo7::model::presets::bravo7_mk2().unwrap()] {
        // Neutrally buoyant: every body displaces its own mass of water at its COM → no holding torque.
        let mut neutral = with_buoyancy(&model, |m| m / rho, |_| 1.0);
        neutral = neutral.with_medium(Medium::with_density(rho)).unwrap();
        // COB on COM: gravity + buoyancy = gravity alone with each mass replaced by m − ρV.
        let mut wet = with_buoyancy(&model, |m| 0.4 * m / rho, |_| 1.0);
        wet = wet.with_medium(Medium::with_density(rho)).unwrap();
        let lighter = with_buoyancy(&model, |_| 0.0, |_| 0.6);
        let (mut d1, mut d2, mut d3) = (Data::new(&neutral), Data::new(&wet), Data::new(&lighter));
        let mut scale: f64 = 0.0;
        for _ in 0..STATES {
            let q = random_q(&model, &mut rng);
            assert!(gravity_torque(&neutral, &mut d1, &q).unwrap().amax() < 1e-12);
            let gw = gravity_torque(&wet, &mut d2, &q).unwrap().clone();
            let gl = gravity_torque(&lighter, &mut d3, &q).unwrap();
            assert!((&gw - gl).amax() < 1e-12, "{}", model.name());
            scale = scale.max(gw.amax());
        }
        assert!(scale > 1.0, "the check compared real torques ({scale} N·m)");
    }
}

#[test]
fn the_thesis_eq_7_14_torques_are_reproduced_once_its_conventions_are_undone() {
    // τ_d = G(q_d) of Appendix D: N·mm, and P = Σ m gᵀ r_c with g = (0, 0, −9.81), the negative of the
    // physical potential. So τ_d = −1000 · gravity_torque(q_d).
    let model = bravo7::model::presets::thesis().unwrap();
    let mut data = Data::new(&model);
    let q_d = [0.0, FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, 0.0];
    let g = gravity_torque(&model, &mut data, &q_d).unwrap();
    let tau_d = [0.0, -6132.9, -6026.4, -45.8, 1271.9, 0.0];
    for i in 0..6 {
        assert!((-1000.0 * g[i] - tau_d[i]).abs() < 0.05, "joint {}: {} vs {}", i + 1, -1000.0 * g[i], tau_d[i]);
    }
}

#[test]
fn bad_dynamics_inputs_are_named_errors() {
    let model = bravo7::model::presets::bravo7().unwrap();
    let mut data = Data::new(&model);
    let q = [0.0; 6];
    assert!(matches!(rnea(&model, &mut data, &q, &[0.0; 5], &q), Err(bravo7::Error::SizeMismatch { what: "qd", .. })));
    assert!(matches!(aba(&model, &mut data, &q, &q, &[f64::NAN; 6]), Err(bravo7::Error::NonFinite { what: "tau", .. })));
    assert!(matches!(
        rnea_with_wrenches(&model, &mut data, &q, &q, &q, &[Vector6::zeros(); 6]),
        Err(bravo7::Error::SizeMismatch { what: "f_ext (dof + 1 wrenches)", .. })
    ));
    let m = model.clone();
    assert!(m.clone().with_medium(Medium::with_density(-1.0)).is_err());
    assert!(m.clone().with_payload(Some(Payload::point_mass(f64::NAN, Vector3::zeros()))).is_err());
    // Principal moments (0.1, 0.1, 0.3) kg·m² break I1 + I2 >= I3: no body has them. A thin rod's
    // (0, I, I) and a point mass's zeros are bodies, at the edge of the inequality.
    let payload = |moments: [f64; 3]| Payload {
        inertia: Inertia::new(1.0, Vector3::zeros(), Matrix3::from_diagonal(&Vector3::from(moments))),
        volume: 0.0,
        center_of_buoyancy: Vector3::zeros(),
    };
    let error = m.clone().with_payload(Some(payload([0.1, 0.1, 0.3]))).unwrap_err().to_string();
    assert!(error.contains("payload") && error.contains("triangle inequality"), "{error}");
    assert!(m.clone().with_payload(Some(payload([0.0, 0.2, 0.2]))).is_ok());
    assert!(m.clone().with_payload(Some(payload([0.0, 0.0, 0.0]))).is_ok());
}

/// A workspace made for the arm in air serves it in water, with or without a cylinder changed (with
/// the same results as a new one); one made for a model with fewer bodies than the water model has
/// cylinders serves its kinematics, and is refused, by name, by the dynamics that keep something per
/// cylinder in water (RNEA, ABA, the Coriolis matrix).
#[test]
fn a_workspace_serves_its_arm_in_any_medium_and_refuses_another_model() {
    let air = bravo7::model::presets::bravo7().unwrap();
    let water = air.clone().with_medium(Medium::fresh_water()).unwrap();
    let fewer = water.clone().with_hydrodynamics(3, None).unwrap();
    let mut reused = Data::new(&air);
    let mut rng = Rng::new(5);
    for model in [&water, &fewer] {
        let mut fresh = Data::new(model);
        for _ in 0..50 {
            let (q, v, a) = random_state(model, &mut rng);
            let tau = rnea(model, &mut fresh, &q, &v, &a).unwrap().clone();
            assert_eq!(&tau, rnea(model, &mut reused, &q, &v, &a).unwrap());
            let qdd = aba(model, &mut fresh, &q, &v, tau.as_slice()).unwrap().clone();
            assert_eq!(&qdd, aba(model, &mut reused, &q, &v, tau.as_slice()).unwrap());
            let c = coriolis_matrix(model, &mut fresh, &q, &v).unwrap().clone();
            assert_eq!(&c, coriolis_matrix(model, &mut reused, &q, &v).unwrap());
        }
    }
    // The thesis model: the same six joints, six bodies (bravo7 has seven cylinders in water).
    let thesis = bravo7::model::presets::thesis().unwrap();
    assert_eq!(thesis.dof(), water.dof());
    let (mut other, mut fresh) = (Data::new(&thesis), Data::new(&water));
    let q = [0.1; 6];
    assert_eq!(
        bravo7::kinematics::forward_kinematics(&water, &mut other, &q).unwrap(),
        bravo7::kinematics::forward_kinematics(&water, &mut fresh, &q).unwrap()
    );
    for result in [
        rnea(&water, &mut other, &q, &q, &q).map(|_| ()),
        aba(&water, &mut other, &q, &q, &q).map(|_| ()),
        coriolis_matrix(&water, &mut other, &q, &q).map(|_| ()),
    ] {
        assert!(
            matches!(
                result,
                Err(bravo7::Error::SizeMismatch {
                    what: "data (workspace for a model with fewer hydrodynamic cylinders)",
                    expected: 7,
                    got: 6
                })
            ),
            "{result:?}"
        );
    }
}

/// A prismatic joint moving one cylinder in water: drag and added mass against their formulas.
#[test]
fn drag_and_added_mass_of_a_cylinder_follow_strip_theory() {
    use bravo7::model::{Body, JointKind, JointLimits, JointSpec, ModelBuilder};
    use nalgebra::IsometryMatrix3;
    let (rho, length, radius, mass) = (1000.0, 0.3, 0.04, 2.0);
    for (axis, normal) in [(Vector3::x(), true), (Vector3::z(), false)] {
        let body = Body {
            name: "cylinder".into(),
            joint: Some(0),
            inertia: Inertia::new(mass, Vector3::zeros(), Matrix3::from_diagonal(&Vector3::new(0.02, 0.02, 0.002))),
            volume: std::f64::consts::PI * radius * radius * length,
            center_of_buoyancy: Vector3::zeros(),
            hydrodynamics: Some(Hydrodynamics::cylinder(Vector3::zeros(), Vector3::z(), length, radius)),
        };
        let spec = JointSpec { name: "slide".into(), kind: JointKind::Prismatic, axis, continuous: false, limits: JointLimits::NONE };
        let mut model =
            ModelBuilder::new("slider").joint(spec, IsometryMatrix3::identity(), IsometryMatrix3::identity()).body(body).build().unwrap();
        model = model.with_medium(Medium { gravity: Vector3::zeros(), ..Medium::with_density(rho) }).unwrap();
        let mut data = Data::new(&model);
        let speed = 0.7;
        let drag = rnea(&model, &mut data, &[0.0], &[speed], &[0.0]).unwrap()[0];
        let inertia = rnea(&model, &mut data, &[0.0], &[0.0], &[1.0]).unwrap()[0];
        let section = std::f64::consts::PI * radius * radius;
        if normal {
            // ½ ρ C_D (2 r L) v², C_D = 1.2; added mass C_a ρ π r² L, C_a = 1.
            assert!((drag - 0.5 * rho * 1.2 * 2.0 * radius * length * speed * speed).abs() < 1e-12, "{drag}");
            assert!((inertia - (mass + rho * section * length)).abs() < 1e-12, "{inertia}");
        } else {
            // Along the axis: end-face drag ½ ρ C_ax π r² v², C_ax = 0.82; no added mass.
            assert!((drag - 0.5 * rho * 0.82 * section * speed * speed).abs() < 1e-12, "{drag}");
            assert!((inertia - mass).abs() < 1e-12, "{inertia}");
        }
        // Drag opposes the motion: moving the other way reverses it.
        assert!((rnea(&model, &mut data, &[0.0], &[-speed], &[0.0]).unwrap()[0] + drag).abs() < 1e-12);
    }
}

#[test]
fn drag_and_friction_only_ever_take_power() {
    let mut rng = Rng::new(39);
    for (name, model) in scenarios() {
        let lossless = conservative(&model);
        let mut still = model.clone();
        let medium = Medium { current: Vector3::zeros(), ..model.environment().medium };
        still = still.with_medium(medium).unwrap();
        let (mut d1, mut d2) = (Data::new(&still), Data::new(&lossless));
        let mut worst: f64 = f64::INFINITY;
        for _ in 0..STATES {
            let (q, v, a) = random_state(&still, &mut rng);
            let loss = rnea(&still, &mut d1, &q, &v, &a).unwrap() - rnea(&lossless, &mut d2, &q, &v, &a).unwrap();
            worst = worst.min(DVector::from_column_slice(&v).dot(&loss));
        }
        assert!(worst >= -1e-12, "{name}: drag/friction delivered power {worst}");
        let has_drag = model.environment().medium.density > 0.0 && model.bodies().iter().any(|b| b.hydrodynamics.is_some());
        let env = model.environment();
        let has_friction = env.friction_enabled && env.friction.iter().any(|f| f.coulomb > 0.0 || f.viscous > 0.0);
        let lossy = has_drag || has_friction;
        assert_eq!(worst > 0.0, lossy, "{name}: min power taken {worst}");
    }
}

#[test]
fn urdf_export_loads_back_with_the_same_kinematics_and_dynamics() {
    use bravo7::kinematics::forward_kinematics;
    use bravo7::model::urdf::from_urdf_str;
    let mut rng = Rng::new(40);
    for base in support::presets().into_iter().chain(support::unusual_models()) {
        let mut with_payload = base.clone();
        with_payload = with_payload
            .with_payload(Some(Payload {
                inertia: Inertia::new(0.5, Vector3::new(0.01, 0.02, 0.03), Matrix3::from_diagonal(&Vector3::new(1e-3, 2e-3, 2.5e-3))),
                volume: 0.0,
                center_of_buoyancy: Vector3::zeros(),
            }))
            .unwrap();
        for model in [base.clone(), with_payload] {
            let mut model = model;
            model = model.with_friction_enabled(false).unwrap(); // URDF carries no friction
            let xml = model.to_urdf();
            let back = from_urdf_str(&xml, Some("base_link"), Some("tool")).unwrap();
            assert_eq!(back.dof(), model.dof());
            let (mut d1, mut d2) = (Data::new(&model), Data::new(&back));
            for _ in 0..STATES {
                let (q, v, a) = random_state(&model, &mut rng);
                let (t1, t2) = (*forward_kinematics(&model, &mut d1, &q).unwrap(), *forward_kinematics(&back, &mut d2, &q).unwrap());
                assert!((t1.to_homogeneous() - t2.to_homogeneous()).amax() < 1e-12);
                for i in 0..model.dof() {
                    let (l1, l2) = (d1.frame_pose(&model, bravo7::Frame::Link(i)), d2.joint_frame(i));
                    // URDF link i+1 is the joint frame: same axis and a point on it.
                    let z1 = (l1.rotation * model.link_offset(i).rotation.inverse()) * Vector3::z();
                    assert!((z1 - l2.rotation * Vector3::z()).amax() < 1e-12);
                }
                assert!(rel(rnea(&back, &mut d2, &q, &v, &a).unwrap(), rnea(&model, &mut d1, &q, &v, &a).unwrap()) < 1e-10);
                let m1 = mass_matrix(&model, &mut d1, &q).unwrap().clone();
                assert!((mass_matrix(&back, &mut d2, &q).unwrap() - &m1).amax() < 1e-10 * m1.amax());
                assert!(rel(gravity_torque(&back, &mut d2, &q).unwrap(), gravity_torque(&model, &mut d1, &q).unwrap()) < 1e-10);
                let tau = vec![1.0; model.dof()];
                assert!(rel(aba(&back, &mut d2, &q, &v, &tau).unwrap(), aba(&model, &mut d1, &q, &v, &tau).unwrap()) < 1e-9);
            }
        }
    }
}

/// `model` with friction (Coulomb, viscous, a smoothing velocity of its own) and armature on every joint.
fn with_friction(model: &Model) -> Model {
    use bravo7::model::JointFriction;
    let n = model.dof();
    let friction =
        (0..n).map(|i| JointFriction { coulomb: 0.5 + 0.1 * i as f64, viscous: 1.0 + 0.2 * i as f64, smoothing_velocity: 0.02 }).collect();
    model.clone().with_friction(friction).unwrap().with_armature((0..n).map(|i| 0.01 * (i + 1) as f64).collect()).unwrap()
}

#[test]
fn the_regressor_times_the_model_parameters_is_rnea() {
    use bravo7::dynamics::{parameter_count, parameters, regressor};
    let mut rng = Rng::new(41);
    for (name, base) in scenarios() {
        for model in [base.clone(), with_friction(&base)] {
            let mut data = Data::new(&model);
            let pi = parameters(&model);
            let mut y = DMatrix::zeros(model.dof(), parameter_count(&model));
            for _ in 0..300 {
                let (q, v, a) = random_state(&model, &mut rng);
                regressor(&model, &mut data, &q, &v, &a, &mut y).unwrap();
                let tau = rnea(&model, &mut data, &q, &v, &a).unwrap().clone();
                let err = (&y * &pi - &tau).amax() / tau.amax().max(1.0);
                assert!(err < 1e-10, "{name}: |Y π − rnea| = {err:e}");
            }
        }
    }
}

#[test]
fn a_model_made_from_other_parameters_has_the_torques_the_regressor_predicts() {
    use bravo7::dynamics::{parameter_layout, parameters, regressor, regressor::ParameterKind, with_parameters};
    let mut rng = Rng::new(42);
    for (name, base) in scenarios() {
        let model = with_friction(&base);
        let water = model.environment().medium.density > 0.0;
        // Scale every parameter that scales physically (mass properties together, so the inertia
        // stays consistent), by its own factor.
        let mut pi = parameters(&model);
        let layout = parameter_layout(&model);
        let joint_scale: Vec<f64> = (0..model.dof()).map(|_| rng.uniform(0.8, 1.2)).collect();
        for (k, p) in layout.iter().enumerate() {
            pi[k] *= match p.kind {
                ParameterKind::Mass | ParameterKind::FirstMoment(_) | ParameterKind::Inertia(_) => joint_scale[p.joint],
                ParameterKind::BuoyancyMass | ParameterKind::BuoyancyMoment(_) if !water => 1.0,
                _ => rng.uniform(0.8, 1.2),
            };
        }
        let other = with_parameters(&model, pi.as_slice()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(other.environment().payload.is_none());
        let back = parameters(&other);
        assert!((&back - &pi).amax() < 1e-9 * pi.amax(), "{name}: parameters do not round-trip");
        let mut data = Data::new(&model);
        let mut data_other = Data::new(&other);
        let mut y = DMatrix::zeros(model.dof(), pi.len());
        for _ in 0..100 {
            let (q, v, a) = random_state(&model, &mut rng);
            regressor(&model, &mut data, &q, &v, &a, &mut y).unwrap();
            let tau = rnea(&other, &mut data_other, &q, &v, &a).unwrap().clone();
            let err = (&y * &pi - &tau).amax() / tau.amax().max(1.0);
            assert!(err < 1e-10, "{name}: |Y π' − rnea(model(π'))| = {err:e}");
        }
    }
}

#[test]
fn parameters_that_make_no_body_are_named_errors() {
    use bravo7::dynamics::{parameters, with_parameters};
    let model = support::presets().remove(1).with_medium(Medium::fresh_water()).unwrap();
    let pi = parameters(&model);
    let message = |pi: &[f64]| with_parameters(&model, pi).unwrap_err().to_string();
    assert!(message(&pi.as_slice()[1..]).contains("parameters"));
    let mut bad = pi.clone();
    bad[17] = -1.0;
    assert!(message(bad.as_slice()).contains("m2 must be > 0"), "{}", message(bad.as_slice()));
    let mut bad = pi.clone();
    bad[4] = -1.0; // Ixx1 about the origin
    assert!(message(bad.as_slice()).contains("joint 1"));
    let mut bad = pi.clone();
    bad[10] = -0.1;
    assert!(message(bad.as_slice()).contains("rhoV1"));
    let mut bad = pi.clone();
    bad[14] = -2.0;
    assert!(message(bad.as_slice()).contains("friction"));
    let mut bad = pi.clone();
    bad[3] = f64::NAN;
    assert!(message(bad.as_slice()).contains("NaN") || message(bad.as_slice()).contains("non-finite"));
}

#[test]
fn a_regressor_that_would_overflow_is_an_error_not_infinity() {
    use bravo7::dynamics::{parameter_count, regressor};
    let model = support::presets().remove(0);
    let mut data = Data::new(&model);
    let mut y = DMatrix::zeros(model.dof(), parameter_count(&model));
    let q = vec![0.3; model.dof()];
    let fast = vec![1e200; model.dof()];
    let err = regressor(&model, &mut data, &q, &fast, &fast, &mut y).unwrap_err().to_string();
    assert!(err.contains("regressor"), "{err}");
    // Ordinary states pass without the scan.
    regressor(&model, &mut data, &q, &[1.0; 6][..model.dof()], &[2.0; 6][..model.dof()], &mut y).unwrap();
    assert!(y.iter().all(|x| x.is_finite()));
    let mut wrong = DMatrix::zeros(model.dof() + 1, parameter_count(&model));
    assert!(regressor(&model, &mut data, &q, &q, &q, &mut wrong).unwrap_err().to_string().contains("regressor output"));
}
