//! Inverse dynamics by the recursive Newton–Euler algorithm: in the joint frames, or in world
//! coordinates with external wrenches.

use nalgebra::{DVector, Vector3, Vector6};

use super::fluid::{add_cylinder_forces, add_fluid_forces, lift_force, record_motion, CylinderGeometry};
use super::placements::{force_to_parent, joint_component};
use super::world::{body_bias, check, gravity_acceleration, setup, subtract_external_forces, BodyInertia};
use crate::data::Data;
use crate::error::{check_result, Result};
use crate::model::{JointKind, Model};
use crate::spatial::{cross_force, cross_motion};

/// Joint torques (N·m, or N for prismatic joints) for positions `q`, velocities `v` and accelerations
/// `a` (each `dof` long, rad, rad/s, rad/s²), with the model's environment (gravity, buoyancy, drag,
/// added mass, payload, friction, armature). No allocation.
pub fn rnea<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], a: &[f64]) -> Result<&'d DVector<f64>> {
    rnea_impl(model, data, q, v, a, None)?;
    check_result("rnea", "q, qd, qdd", data.dyn_.tau.as_slice())?;
    Ok(&data.dyn_.tau)
}

/// [`rnea`] with external wrenches on the robot: `fext` holds `dof + 1` wrenches `[force; torque]`
/// (N, N·m) in world axes, the first `dof` applied at the origins of link frames {1}..{dof}, the last at
/// the tool origin — the wrenches the environment exerts on the arm.
pub fn rnea_with_wrenches<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    fext: &[Vector6<f64>],
) -> Result<&'d DVector<f64>> {
    rnea_impl(model, data, q, v, a, Some(fext))?;
    check_result("rnea", "q, qd, qdd, f_ext", data.dyn_.tau.as_slice())?;
    Ok(&data.dyn_.tau)
}

/// Everything but the inertial term: `rnea(q, v, 0)` = `C(q, v) v + g(q)` + drag + friction (and, in
/// a current, the current's forces). No allocation.
pub fn nonlinear_effects<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> Result<&'d DVector<f64>> {
    super::with_zeros(data, |data, zeros| rnea_impl(model, data, q, v, zeros, None).map(|_| ()))?;
    check_result("nonlinear_effects", "q, qd", data.dyn_.tau.as_slice())?;
    Ok(&data.dyn_.tau)
}

fn rnea_impl<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    fext: Option<&[Vector6<f64>]>,
) -> Result<&'d DVector<f64>> {
    match fext {
        Some(_) => rnea_world(model, data, q, v, a, fext),
        None => rnea_joint_frames(model, data, q, v, a),
    }
}

/// RNEA in world coordinates on the forward-kinematics frames: for external wrenches (given in world
/// axes at the link origins), and the reference the joint-frame RNEA is tested against.
fn rnea_world<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    fext: Option<&[Vector6<f64>]>,
) -> Result<&'d DVector<f64>> {
    check(model, "qd", v)?;
    check(model, "qdd", a)?;
    setup(model, data, q, BodyInertia::WithRods)?;
    let n = model.dof();
    let a_g = gravity_acceleration(model);
    let water = model.dynamics().water;
    let mut vel = Vector6::zeros();
    let mut acc = a_g;
    for i in 0..n {
        let s = data.dyn_.s[i];
        let sq = s * v[i];
        vel += sq;
        acc += s * a[i] + cross_motion(&vel, &sq);
        data.dyn_.f[i] = data.dyn_.inertia[i].mul(&acc) + body_bias(data, i, &vel);
        if water {
            record_motion(model, &mut data.dyn_, i, &vel, &(acc - a_g), &model.dynamics().current);
        }
    }
    add_fluid_forces(model, data);
    if let Some(w) = fext {
        // The environment's wrenches reduce what the joints must supply.
        subtract_external_forces(model, data, w)?;
    }
    let joints = &model.dynamics().joints;
    let mut total = Vector6::zeros();
    for i in (0..n).rev() {
        total += data.dyn_.f[i];
        let jd = &joints[i];
        data.dyn_.tau[i] = data.dyn_.s[i].dot(&total) + jd.friction.torque(v[i]) + jd.armature * a[i];
    }
    Ok(&data.dyn_.tau)
}

/// RNEA in the joint frames, without external wrenches: each body's inertia (with its cylinders'
/// rods in a fluid) stays the constant one of its joint frame (no forward kinematics, no inertia
/// moved to world axes), and motions are carried down, forces up, the DH-reduced placements
/// (`X_i = P_i Tz Rz(θ_i)`). The joint moves about (revolute) or along (prismatic) its frame's `z`,
/// so `S_i` is a unit vector and `τ_i = S_iᵀ f_i` one component of the force. Gravity enters as the
/// base acceleration `[−g; 0]`; in a fluid gravity and the current are free vectors carried down
/// with the motions, and the fluid's forces are computed on the cylinders' constant geometry in their
/// joints' frames.
fn rnea_joint_frames<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], a: &[f64]) -> Result<&'d DVector<f64>> {
    data.check_model(model)?;
    model.check_q("q", q)?;
    check(model, "qd", v)?;
    check(model, "qdd", a)?;
    let n = model.dof();
    let joints = model.joints();
    let dyn_ = model.dynamics();
    let water = dyn_.water;
    if water {
        data.check_cylinders(model)?;
    }
    let dd = &mut data.dyn_;
    super::placements::joint_placements(model, q, &mut dd.xr, &mut dd.xp);
    // Gravity and the current in the axes of the current joint frame.
    let mut g = dd.xr[0].tr_mul(&dyn_.gravity);
    let mut current = if dyn_.flowing { dd.xr[0].tr_mul(&dyn_.current) } else { Vector3::zeros() };
    let (mut w, mut lin) = (Vector3::zeros(), Vector3::zeros());
    let (mut dw, mut dlin) = (Vector3::zeros(), -g);
    for i in 0..n {
        if i > 0 {
            // Motion transform into frame i: ω' = Rᵀ ω, v' = Rᵀ (v + ω × p), for velocity and acceleration.
            let (r, p) = (&dd.xr[i], &dd.xp[i]);
            lin = r.tr_mul(&(lin + w.cross(p)));
            w = r.tr_mul(&w);
            dlin = r.tr_mul(&(dlin + dw.cross(p)));
            dw = r.tr_mul(&dw);
            if water {
                g = r.tr_mul(&g);
                if dyn_.flowing {
                    current = r.tr_mul(&current);
                }
            }
        }
        let (qd, qdd) = (v[i], a[i]);
        match joints[i].kind {
            JointKind::Revolute => {
                // a += v × S q̇ + S q̈ with S = [0; z]; v += S q̇.
                dlin += Vector3::new(lin.y, -lin.x, 0.0) * qd;
                dw += Vector3::new(w.y * qd, -w.x * qd, qdd);
                w.z += qd;
            }
            JointKind::Prismatic => {
                // S = [z; 0].
                dlin += Vector3::new(w.y * qd, -w.x * qd, qdd);
                lin.z += qd;
            }
        }
        // f = I a + v ×* (I v), with I the joint's constant inertia.
        let inertia = super::inertial_inertia(&dyn_.joints[i]);
        let vel = Vector6::new(lin.x, lin.y, lin.z, w.x, w.y, w.z);
        let acc = Vector6::new(dlin.x, dlin.y, dlin.z, dw.x, dw.y, dw.z);
        dd.f[i] = inertia.mul(&acc) + cross_force(&vel, &inertia.mul(&vel));
        if water {
            let jd = &dyn_.joints[i];
            dd.f[i] += lift_force(model, jd, &g, &jd.lift_moment, &current, &jd.rod_h, &w);
            // The added mass responds to the true acceleration, acc − [−g; 0].
            record_motion(model, dd, i, &vel, &Vector6::new(dlin.x + g.x, dlin.y + g.y, dlin.z + g.z, dw.x, dw.y, dw.z), &current);
        }
    }
    if water {
        add_cylinder_forces(model, dd, CylinderGeometry::JointFrames);
    }
    let mut f = Vector6::zeros();
    for i in (0..n).rev() {
        if i + 1 < n {
            f = force_to_parent(&dd.xr[i + 1], &dd.xp[i + 1], &f);
        }
        f += dd.f[i];
        let jd = &dyn_.joints[i];
        dd.tau[i] = joint_component(joints[i].kind, &f) + jd.friction.torque(v[i]) + jd.armature * a[i];
    }
    Ok(&data.dyn_.tau)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::test_chains::{presets_and_random_chains, wet_payload};
    use crate::model::{presets, Inertia, Medium, Payload};
    use crate::random::Rng;
    use nalgebra::Matrix3;

    /// The joint-frame RNEA against the world-coordinate one on 300 random states of `model`
    /// (positions, velocities and accelerations in ±3), to 1e-12 of the torques' scale; returns the
    /// number of states.
    fn assert_joint_frames_match_world(model: &Model, rng: &mut Rng) -> usize {
        let mut data = Data::new(model);
        let dof = model.dof();
        let mut x = vec![0.0; 3 * dof];
        for _ in 0..300 {
            rng.fill_uniform(&mut x, -3.0, 3.0);
            let (q, rest) = x.split_at(dof);
            let (v, a) = rest.split_at(dof);
            let local = rnea_joint_frames(model, &mut data, q, v, a).unwrap().clone();
            let world = rnea_world(model, &mut data, q, v, a, None).unwrap();
            let scale = world.amax().max(1.0);
            assert!((&local - world).amax() <= 1e-12 * scale, "{}: {:e}", model.name(), (&local - world).amax() / scale);
        }
        300
    }

    /// The joint-frame RNEA against the world-coordinate one, in air, on every preset (with and without
    /// a payload and joint friction) and on random chains with prismatic joints and general placements.
    #[test]
    fn joint_frame_and_world_rnea_agree_in_air() {
        let mut rng = Rng::new(31);
        let models = presets_and_random_chains(&mut rng);
        let payload = Payload {
            inertia: Inertia::new(0.7, Vector3::new(0.01, -0.02, 0.04), Matrix3::from_diagonal(&Vector3::new(1e-3, 2e-3, 1.5e-3))),
            volume: 0.0,
            center_of_buoyancy: Vector3::zeros(),
        };
        let mut checked = 0;
        for model in models {
            let loaded = model.clone().with_payload(Some(payload)).unwrap();
            for model in [model, loaded] {
                assert!(!model.dynamics().water);
                checked += assert_joint_frames_match_world(&model, &mut rng);
            }
        }
        assert_eq!(checked, 2 * 300 * (presets::PRESET_NAMES.len() + 8));
    }

    /// The same in fresh water with a payload and in sea water with a current: buoyancy, drag and
    /// added mass on the cylinders' joint-frame geometry against their world geometry.
    #[test]
    fn joint_frame_and_world_rnea_agree_in_water() {
        let mut rng = Rng::new(37);
        let models = presets_and_random_chains(&mut rng);
        let payload = wet_payload();
        let mut with_cylinders = 0;
        for model in models {
            let wet = model.clone().with_medium(Medium::fresh_water()).unwrap().with_payload(Some(payload)).unwrap();
            let current = wet.clone().with_medium(Medium { current: Vector3::new(0.3, -0.2, 0.05), ..Medium::sea_water() }).unwrap();
            for model in [wet, current] {
                with_cylinders += usize::from(!model.dynamics().cylinders.is_empty());
                assert_joint_frames_match_world(&model, &mut rng);
            }
        }
        assert!(with_cylinders >= 2 * (presets::PRESET_NAMES.len() - 1 + 8), "{with_cylinders}");
    }
}
