//! Forward dynamics by the articulated-body algorithm (Featherstone), world coordinates.

use nalgebra::{DVector, Vector6};

use super::fluid::{add_fluid_forces, record_motion};
use super::world::{body_bias, check, gravity_acceleration, setup, subtract_external_forces, total_inertia, BodyInertia};
use crate::data::Data;
use crate::error::Result;
use crate::model::Model;
use crate::spatial::cross_motion;

/// Joint accelerations `q̈` (rad/s²) for positions `q`, velocities `v` and joint torques `tau`, with the
/// model's environment — the inverse of [`super::rnea`]. No allocation.
pub fn aba<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], tau: &[f64]) -> Result<&'d DVector<f64>> {
    aba_impl(model, data, q, v, tau, None)?;
    check_aba_result(data, "q, qd, tau")
}

/// [`aba`] with external wrenches, laid out as for [`super::rnea_with_wrenches`].
pub fn aba_with_wrenches<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    fext: &[Vector6<f64>],
) -> Result<&'d DVector<f64>> {
    aba_impl(model, data, q, v, tau, Some(fext))?;
    check_aba_result(data, "q, qd, tau, f_ext")
}

/// A joint whose subtree has no inertia about its axis (a massless model, or a massless tip) makes
/// the articulated inertia `d = 0` and `q̈` undefined: an error, not NaN.
fn check_aba_result<'d>(data: &'d Data, inputs: &'static str) -> Result<&'d DVector<f64>> {
    if let Some(j) = data.dyn_.d.iter().position(|d| !(*d > 0.0 && d.is_finite())) {
        return Err(crate::error::invalid(
            format!("joint {}", j + 1),
            format!("the bodies it moves have no inertia about its axis (articulated inertia {}), so its acceleration is undefined: give the model bodies (or armature)", data.dyn_.d[j]),
        ));
    }
    crate::error::check_result("aba", inputs, data.dyn_.qdd.as_slice())?;
    Ok(&data.dyn_.qdd)
}

fn aba_impl<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    fext: Option<&[Vector6<f64>]>,
) -> Result<&'d DVector<f64>> {
    check(model, "qd", v)?;
    check(model, "tau", tau)?;
    setup(model, data, q, BodyInertia::WithRods)?;
    let n = model.dof();
    let a_g = gravity_acceleration(model);
    let water = model.dynamics().water;
    // Pass 1: velocities, velocity-product accelerations c_i, isolated inertias and bias forces.
    let mut vel = Vector6::zeros();
    for i in 0..n {
        let sq = data.dyn_.s[i] * v[i];
        vel += sq;
        data.dyn_.c[i] = cross_motion(&vel, &sq);
        data.dyn_.f[i] = body_bias(data, i, &vel);
        if water {
            record_motion(model, &mut data.dyn_, i, &vel, &(-a_g), &model.dynamics().current);
        } else {
            data.dyn_.ia[i] = data.dyn_.inertia[i].matrix();
        }
    }
    if water {
        // The cylinders' forces; then the total inertias (their lines read the cylinders' world
        // geometry, which the setup placed).
        add_fluid_forces(model, data);
        for i in 0..n {
            total_inertia(model, &mut data.dyn_, i);
        }
    }
    if let Some(w) = fext {
        subtract_external_forces(model, data, w)?;
    }
    // Pass 2: articulated inertias, tip to base.
    let joints = &model.dynamics().joints;
    let dd = &mut data.dyn_;
    for i in (0..n).rev() {
        let s = dd.s[i];
        let u_vec = dd.ia[i] * s;
        let d = s.dot(&u_vec) + joints[i].armature;
        let u = tau[i] - joints[i].friction.torque(v[i]) - s.dot(&dd.f[i]);
        dd.u_vec[i] = u_vec;
        dd.d[i] = d;
        dd.u[i] = u;
        if i > 0 {
            let ia = dd.ia[i] - u_vec * u_vec.transpose() / d;
            let pa = dd.f[i] + ia * dd.c[i] + u_vec * (u / d);
            dd.ia[i - 1] += ia;
            dd.f[i - 1] += pa;
        }
    }
    // Pass 3: accelerations, base to tip.
    let mut acc = a_g;
    for i in 0..n {
        acc += dd.c[i];
        let qdd = (dd.u[i] - dd.u_vec[i].dot(&acc)) / dd.d[i];
        acc += dd.s[i] * qdd;
        dd.qdd[i] = qdd;
    }
    Ok(&data.dyn_.qdd)
}
