//! Inverse dynamics by the recursive Newton–Euler algorithm (world coordinates).

use nalgebra::{DVector, Vector6};

use super::fluid::{add_fluid_forces, record_motion};
use super::world::{body_bias, check, gravity_acceleration, setup, subtract_external_forces, BodyInertia};
use crate::data::Data;
use crate::error::{check_result, Result};
use crate::model::Model;
use crate::spatial::cross_motion;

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
    // The workspace's zero vector, lent out for the call (taking an empty DVector allocates nothing).
    let zeros = std::mem::take(&mut data.dyn_.zeros);
    let result = rnea_impl(model, data, q, v, zeros.as_slice(), None).map(|_| ());
    data.dyn_.zeros = zeros;
    result?;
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
            record_motion(model, &mut data.dyn_, i, &vel, &(acc - a_g));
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
