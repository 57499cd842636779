//! The dynamics as a linear function of the model's parameters: `τ = Y(q, q̇, q̈) π`, for
//! identification.
//!
//! # Parameters `π` (the columns of `Y`, in this order)
//! Per joint `j` (1-based in names), [`PER_JOINT`] = 17 columns, everything joint `j` carries lumped
//! (all its bodies, and on the last joint the payload), **in joint frame `j`** (z along the joint
//! axis: the URDF export's `link{j}` frame and Pinocchio's joint frame):
//! - `m` (kg), `mx my mz` = `m c` (kg·m), `Ixx Ixy Iyy Ixz Iyz Izz`: the inertia tensor about the
//!   joint-frame origin (kg·m², standard signs) — Pinocchio's `toDynamicParameters` order;
//! - `rhoV` = `ρ V` (kg) and `rhoVx rhoVy rhoVz` = `ρ V b` (kg·m, `b` the centre of buoyancy):
//!   buoyancy, `−ρ V g` at `b`;
//! - `Fc` (N·m), `Fv` (N·m·s/rad), `Ia` (kg·m²): Coulomb friction on the model's smooth sign
//!   `tanh(q̇ / v_s)` (`v_s` the joint's `smoothing_velocity`, a fixed constant of `Y`, default 0.01
//!   rad/s), viscous friction and armature.
//!
//! Then per body with a hydrodynamic cylinder on a moving joint (model order), [`PER_CYLINDER`] = 4
//! columns: `CD` (normal quadratic drag), `Cax` (end-face drag), `clin` (linear drag, N·s/m²) and
//! `Ca` (added mass). The water's forces are linear in these coefficients with the cylinder's
//! geometry (centre, axis, length, radius) fixed — drag `∝ C |v| v`, added mass `∝ C_a`, both on
//! the velocity relative to the current — and nonlinear in the geometry, which is therefore not a
//! parameter.
//!
//! In air (density 0) the buoyancy and cylinder columns are zero: without a fluid nothing in the
//! model depends on them (and `π` holds `ρV = 0`).
//!
//! # Checks
//! `Y π(model) = rnea` (tests/dynamics.rs, every preset, air and water, friction on); the rigid
//! columns equal Pinocchio's `computeJointTorqueRegressor` (python/tests/test_identify.py).

use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};

use super::fluid::cylinder_columns;
use super::world::{check, gravity_acceleration};
use crate::data::Data;
use crate::error::{invalid, Error, Result};
use crate::kinematics::forward_kinematics;
use crate::model::environment::smooth_sign;
use crate::model::{Body, Inertia, JointKind, Model};
use crate::spatial::cross_motion;
use crate::spatial::motion_subspace;

/// Columns per joint: 10 inertial, 4 buoyancy, Coulomb, viscous, armature.
pub const PER_JOINT: usize = 17;
/// Columns per hydrodynamic cylinder: `C_D`, `C_ax`, `c_lin`, `C_a`.
pub const PER_CYLINDER: usize = 4;
/// Offset of the buoyancy columns within a joint's block.
pub const BUOYANCY: usize = 10;
/// Offset of the friction and armature columns within a joint's block.
pub const FRICTION: usize = 14;

/// What one parameter (one column of the regressor) is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParameterKind {
    /// Mass `m`, kg.
    Mass,
    /// First moment `m c` along axis 0, 1, 2 (x, y, z), kg·m.
    FirstMoment(usize),
    /// Inertia about the joint origin, component 0..6 = xx, xy, yy, xz, yz, zz, kg·m².
    Inertia(usize),
    /// `ρ V`, kg.
    BuoyancyMass,
    /// `ρ V b` along axis 0, 1, 2, kg·m.
    BuoyancyMoment(usize),
    /// Coulomb friction `F_c`, N·m.
    Coulomb,
    /// Viscous friction `B`, N·m·s/rad.
    Viscous,
    /// Armature `J_a`, kg·m².
    Armature,
    /// A cylinder's normal quadratic drag coefficient `C_D`, dimensionless.
    DragNormal,
    /// A cylinder's end-face drag coefficient `C_ax`, dimensionless.
    DragAxial,
    /// A cylinder's linear drag per unit length `c_lin`, N·s/m².
    DragLinear,
    /// A cylinder's added-mass coefficient `C_a`, dimensionless.
    AddedMass,
}

/// One parameter of the regressor: its name, unit, and where it lives in the model.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Short name with the joint number (1-based) or the body name: `m1`, `Ixy3`, `Fc6`,
    /// `CD[link 2]`.
    pub name: String,
    /// SI unit (`N` / `kg` forms for prismatic joints).
    pub unit: &'static str,
    /// Joint index (0-based) that carries it.
    pub joint: usize,
    /// For a cylinder coefficient, the index of its body in [`Model::bodies`].
    pub body: Option<usize>,
    /// What it is.
    pub kind: ParameterKind,
}

const INERTIA_NAMES: [&str; 6] = ["Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz"];
const AXES: [&str; 3] = ["x", "y", "z"];

/// Indices of the bodies that have a cylinder and ride a moving joint, in model order (their
/// order in the regressor's hydrodynamic columns).
fn hydro_bodies(model: &Model) -> impl Iterator<Item = (usize, &Body)> {
    model.bodies().iter().enumerate().filter(|(_, b)| b.joint.is_some() && b.hydrodynamics.is_some())
}

/// Number of parameters (columns) of `model`'s regressor: `17 dof + 4 × cylinders`.
pub fn parameter_count(model: &Model) -> usize {
    PER_JOINT * model.dof() + PER_CYLINDER * hydro_bodies(model).count()
}

/// The parameters in column order, with names and units (allocates; once per model).
pub fn parameter_layout(model: &Model) -> Vec<Parameter> {
    let mut out = Vec::with_capacity(parameter_count(model));
    for (j, joint) in model.joints().iter().enumerate() {
        let k = j + 1;
        let prismatic = joint.kind == JointKind::Prismatic;
        let mut push = |name: String, unit: &'static str, kind| out.push(Parameter { name, unit, joint: j, body: None, kind });
        push(format!("m{k}"), "kg", ParameterKind::Mass);
        for (a, axis) in AXES.iter().enumerate() {
            push(format!("m{axis}{k}"), "kg·m", ParameterKind::FirstMoment(a));
        }
        for (c, name) in INERTIA_NAMES.iter().enumerate() {
            push(format!("{name}{k}"), "kg·m²", ParameterKind::Inertia(c));
        }
        push(format!("rhoV{k}"), "kg", ParameterKind::BuoyancyMass);
        for (a, axis) in AXES.iter().enumerate() {
            push(format!("rhoV{axis}{k}"), "kg·m", ParameterKind::BuoyancyMoment(a));
        }
        let (force, damping, inertia) = if prismatic { ("N", "N·s/m", "kg") } else { ("N·m", "N·m·s/rad", "kg·m²") };
        push(format!("Fc{k}"), force, ParameterKind::Coulomb);
        push(format!("Fv{k}"), damping, ParameterKind::Viscous);
        push(format!("Ia{k}"), inertia, ParameterKind::Armature);
    }
    for (index, body) in hydro_bodies(model) {
        let joint = body.joint.expect("hydro_bodies keeps bodies on moving joints");
        for (name, unit, kind) in [
            ("CD", "1", ParameterKind::DragNormal),
            ("Cax", "1", ParameterKind::DragAxial),
            ("clin", "N·s/m²", ParameterKind::DragLinear),
            ("Ca", "1", ParameterKind::AddedMass),
        ] {
            out.push(Parameter { name: format!("{name}[{}]", body.name), unit, joint, body: Some(index), kind });
        }
    }
    out
}

/// The model's own parameter vector `π` (allocates): `Y π` is [`super::rnea`] for every state.
/// Friction and armature are 0 where the model has them disabled.
pub fn parameters(model: &Model) -> DVector<f64> {
    let mut pi = DVector::zeros(parameter_count(model));
    let dyn_ = model.dynamics();
    for (j, jd) in dyn_.joints.iter().enumerate() {
        let block = &mut pi.as_mut_slice()[PER_JOINT * j..PER_JOINT * (j + 1)];
        let i = &jd.rigid_i;
        block[0] = jd.rigid_mass;
        block[1..4].copy_from_slice(jd.rigid_h.as_slice());
        block[4..10].copy_from_slice(&[i[(0, 0)], i[(0, 1)], i[(1, 1)], i[(0, 2)], i[(1, 2)], i[(2, 2)]]);
        block[BUOYANCY] = jd.buoyancy_mass;
        block[BUOYANCY + 1..BUOYANCY + 4].copy_from_slice(jd.buoyancy_moment.as_slice());
        block[FRICTION] = jd.friction.coulomb;
        block[FRICTION + 1] = jd.friction.viscous;
        block[FRICTION + 2] = jd.armature;
    }
    let first = PER_JOINT * model.dof();
    for (slot, (_, body)) in hydro_bodies(model).enumerate() {
        let h = body.hydrodynamics.expect("hydro_bodies keeps bodies with a cylinder");
        pi.as_mut_slice()[first + PER_CYLINDER * slot..first + PER_CYLINDER * (slot + 1)].copy_from_slice(&[
            h.drag_normal,
            h.drag_axial,
            h.drag_linear,
            h.added_mass,
        ]);
    }
    pi
}

/// A world spatial motion (about the world origin) in a frame at `p` with axes `r` (world ← frame).
#[inline(always)]
fn motion_in_frame(m: &Vector6<f64>, r: &Matrix3<f64>, p: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let lin = Vector3::new(m[0], m[1], m[2]);
    let ang = Vector3::new(m[3], m[4], m[5]);
    (r.tr_mul(&(lin + ang.cross(p))), r.tr_mul(&ang))
}

/// What body `j` needs for its columns, in its own frame (about its origin): velocity `v_o`, `ω`,
/// angular acceleration `α`, the classical acceleration of the origin `a_c = a_o + ω × v_o`
/// (gravity included as `−g`), and gravity `g` itself when in a fluid.
struct BodyMotion {
    w: Vector3<f64>,
    alpha: Vector3<f64>,
    ac: Vector3<f64>,
    g: Option<Vector3<f64>>,
}

/// The 14 rigid and buoyancy entries of row `i` for body `j`: `s · f_c`, `s = [s_l; s_a]` the motion
/// subspace of joint `i` in body `j`'s frame, `f_c` the body's wrench per unit of parameter `c`
/// (`f = I a + v ×* I v` for the inertial ones, `−g` at the body for buoyancy). Written out so that
/// no structural zero is multiplied:
/// - `m`: `s_l · a_c`;
/// - `h = m c` (3): `s_l × α + (s_l · ω) ω − |ω|² s_l + a_c × s_a`;
/// - `I` (6, about the origin): `sym(s_a, α) + sym(s_a × ω, ω)`, `sym(x, y)_c = xᵀ E_c y` for the
///   unit symmetric tensors `E_c` of (xx, xy, yy, xz, yz, zz);
/// - `ρV`: `s_l · g`; `ρV b` (3): `g × s_a`.
#[inline(always)]
fn body_row(s_l: &Vector3<f64>, s_a: &Vector3<f64>, b: &BodyMotion) -> [f64; 14] {
    let mut row = [0.0; 14];
    row[0] = s_l.dot(&b.ac);
    let h = s_l.cross(&b.alpha) + b.w * s_l.dot(&b.w) - s_l * b.w.norm_squared() + b.ac.cross(s_a);
    row[1..4].copy_from_slice(h.as_slice());
    let c = s_a.cross(&b.w);
    let sym = |x: &Vector3<f64>, y: &Vector3<f64>| {
        [x.x * y.x, x.x * y.y + x.y * y.x, x.y * y.y, x.x * y.z + x.z * y.x, x.y * y.z + x.z * y.y, x.z * y.z]
    };
    let (i1, i2) = (sym(s_a, &b.alpha), sym(&c, &b.w));
    for k in 0..6 {
        row[4 + k] = i1[k] + i2[k];
    }
    if let Some(g) = &b.g {
        row[BUOYANCY] = s_l.dot(g);
        let m = g.cross(s_a);
        row[BUOYANCY + 1..BUOYANCY + 4].copy_from_slice(m.as_slice());
    }
    row
}

/// [`body_row`] for a revolute joint's own body: in its joint frame `s = [0; e_z]` (the origin is on
/// the axis), which leaves the z components of the moments.
#[inline(always)]
fn own_axis_row(b: &BodyMotion) -> [f64; 14] {
    let (w, alpha, ac) = (&b.w, &b.alpha, &b.ac);
    let mut row = [0.0; 14];
    row[1] = ac.y;
    row[2] = -ac.x;
    // sym(e_z, α) + sym(e_z × ω, ω), e_z × ω = (−ω_y, ω_x, 0).
    row[5] = w.x * w.x - w.y * w.y;
    row[6] = w.x * w.y;
    row[4] = -row[6];
    row[7] = alpha.x - w.y * w.z;
    row[8] = alpha.y + w.x * w.z;
    row[9] = alpha.z;
    if let Some(g) = &b.g {
        row[BUOYANCY + 1] = g.y;
        row[BUOYANCY + 2] = -g.x;
    }
    row
}

/// The regressor, entry by entry: calls `set(row, column, value)` for every entry that is not
/// structurally zero (each once). The caller zeroes the rest. No allocation.
fn fill(model: &Model, data: &mut Data, q: &[f64], v: &[f64], a: &[f64], mut set: impl FnMut(usize, usize, f64)) -> Result<()> {
    check(model, "qd", v)?;
    check(model, "qdd", a)?;
    forward_kinematics(model, data, q)?;
    let n = model.dof();
    let dyn_ = model.dynamics();
    for (i, joint) in model.joints().iter().enumerate() {
        data.dyn_.s[i] = motion_subspace(joint.kind, &data.joint_frames[i]);
    }
    let a_g = gravity_acceleration(model);
    let first_cylinder = PER_JOINT * n;
    // World velocities and accelerations of every joint's body (RNEA's forward pass).
    let mut vel = Vector6::zeros();
    let mut acc = a_g;
    for i in 0..n {
        let sq = data.dyn_.s[i] * v[i];
        vel += sq;
        acc += data.dyn_.s[i] * a[i] + cross_motion(&vel, &sq);
        data.dyn_.v[i] = vel;
        data.dyn_.c[i] = acc;
    }
    for j in 0..n {
        let frame = &data.joint_frames[j];
        let (r, p) = (frame.rotation.matrix(), &frame.translation.vector);
        let (v_o, w) = motion_in_frame(&data.dyn_.v[j], r, p);
        let (a_o, alpha) = motion_in_frame(&data.dyn_.c[j], r, p);
        let body = BodyMotion { w, alpha, ac: a_o + w.cross(&v_o), g: dyn_.water.then(|| r.tr_mul(&dyn_.gravity)) };
        let columns = if dyn_.water { PER_JOINT - 3 } else { BUOYANCY };
        for i in 0..=j {
            // τ_i = S_i · f: both in body j's frame.
            let row = if i == j && model.joints()[j].kind == JointKind::Revolute {
                own_axis_row(&body)
            } else {
                let (s_l, s_a) = motion_in_frame(&data.dyn_.s[i], r, p);
                body_row(&s_l, &s_a, &body)
            };
            for (c, value) in row.iter().enumerate().take(columns) {
                set(i, PER_JOINT * j + c, *value);
            }
        }
        let friction = &model.environment().friction[j];
        set(j, PER_JOINT * j + FRICTION, smooth_sign(v[j] / friction.smoothing_velocity));
        set(j, PER_JOINT * j + FRICTION + 1, v[j]);
        set(j, PER_JOINT * j + FRICTION + 2, a[j]);
        if dyn_.water {
            let x = data.dyn_.c[j] - a_g;
            let s = &data.dyn_.s;
            cylinder_columns(model, data, j, &data.dyn_.v[j], &x, |slot, cols| {
                for i in 0..=j {
                    for (c, col) in cols.iter().enumerate() {
                        set(i, first_cylinder + PER_CYLINDER * slot + c, s[i].dot(col));
                    }
                }
            });
        }
    }
    Ok(())
}

/// The regressor `Y(q, q̇, q̈)` into `out`, shape `(dof, parameter_count)`: `Y π = rnea(q, q̇, q̈)`
/// for the model's parameters `π` ([`parameters`]); columns as in the module docs. `q`, `qd`,
/// `qdd`: `dof` values each (rad, rad/s, rad/s²). No allocation.
pub fn regressor(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut DMatrix<f64>) -> Result<()> {
    check_out(model, out.nrows() * out.ncols(), out.nrows() == model.dof())?;
    // A memset (nalgebra's `fill` walks the matrix element by element).
    out.as_mut_slice().fill(0.0);
    let rows = out.nrows();
    let values = out.as_mut_slice();
    fill(model, data, q, qd, qdd, |i, c, x| values[c * rows + i] = x)?;
    check_finite(qd, qdd, out.as_slice())
}

/// Every entry is a polynomial of degree at most 2 in `q̇, q̈` (sines and cosines of `q`, the
/// model's values bounded by `MAX_MAGNITUDE`): for states below `SURELY_FINITE` it cannot overflow,
/// and scanning the output is left to the states that could.
const SURELY_FINITE: f64 = 1e50;

fn check_finite(qd: &[f64], qdd: &[f64], out: &[f64]) -> Result<()> {
    if qd.iter().chain(qdd).all(|x| x.abs() <= SURELY_FINITE) {
        return Ok(());
    }
    crate::error::check_result("regressor", "q, qd, qdd", out)
}

/// [`regressor`] into a row-major slice of `dof × parameter_count` values (a NumPy `(dof, p)`
/// array's buffer). No allocation.
pub fn regressor_row_major(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) -> Result<()> {
    check_out(model, out.len(), true)?;
    out.fill(0.0);
    let p = parameter_count(model);
    fill(model, data, q, qd, qdd, |i, c, x| out[i * p + c] = x)?;
    check_finite(qd, qdd, out)
}

fn check_out(model: &Model, len: usize, rows_ok: bool) -> Result<()> {
    let expected = model.dof() * parameter_count(model);
    if len != expected || !rows_ok {
        return Err(Error::SizeMismatch { what: "regressor output (dof × parameter_count)", expected, got: len });
    }
    Ok(())
}

/// A model whose parameters are `pi` (column order of [`parameter_layout`], `parameter_count`
/// values), everything else (kinematics, limits, cylinder geometry, friction smoothing, encoder)
/// as `model`'s: `Y π` of the result is `Y pi`. Allocates.
///
/// How the lumped parameters go back into bodies: joint `j`'s first body takes its whole inertia
/// (expressed in the body's frame) and, in a fluid, its whole buoyancy (`V = ρV / ρ`, `b = ρVb / ρV`;
/// `b` at the COM when `ρV = 0`); the joint's other bodies become massless shells that keep their
/// cylinders; the payload is folded into the last joint's body and removed. Friction and armature are
/// enabled with `pi`'s values. In air the buoyancy entries must be 0 (nothing in the dynamics
/// depends on them) and the bodies keep their volumes.
///
/// Errors name the parameter block: a lumped inertia that is not physically consistent (mass ≤ 0,
/// tensor about the COM not positive definite or against the triangle inequality), a negative
/// volume, friction, armature or coefficient, non-finite values, a wrong length.
pub fn with_parameters(model: &Model, pi: &[f64]) -> Result<Model> {
    let n = model.dof();
    let count = parameter_count(model);
    if pi.len() != count {
        return Err(Error::SizeMismatch { what: "parameters (parameter_count)", expected: count, got: pi.len() });
    }
    if let Some(index) = pi.iter().position(|x| !x.is_finite()) {
        return Err(Error::NonFinite { what: "parameters", index, value: pi[index] });
    }
    let rho = model.environment().medium.density;
    let mut bodies: Vec<Body> = model.bodies().to_vec();
    for j in 0..n {
        let block = &pi[PER_JOINT * j..PER_JOINT * (j + 1)];
        let what = format!("parameters of joint {} ({})", j + 1, model.joints()[j].name);
        let mass = block[0];
        if !(mass > 0.0) {
            return Err(invalid(what, format!("mass m{} must be > 0 kg, got {mass}", j + 1)));
        }
        let com = Vector3::new(block[1], block[2], block[3]) / mass;
        let i_o = Matrix3::new(block[4], block[5], block[7], block[5], block[6], block[8], block[7], block[8], block[9]);
        let lumped = Inertia::from_origin_tensor(mass, com, i_o);
        lumped.validate(&what)?;
        let (rho_v, rho_vb) = (block[BUOYANCY], Vector3::new(block[BUOYANCY + 1], block[BUOYANCY + 2], block[BUOYANCY + 3]));
        if rho > 0.0 && rho_v < 0.0 {
            return Err(invalid(what, format!("rhoV{} must be >= 0 kg (a volume), got {rho_v}", j + 1)));
        }
        if rho == 0.0 && (rho_v != 0.0 || rho_vb != Vector3::zeros()) {
            return Err(invalid(what, "in air (density 0) the buoyancy parameters must be 0: nothing depends on them"));
        }
        let on_joint: Vec<usize> = (0..bodies.len()).filter(|&b| bodies[b].joint == Some(j)).collect();
        let Some((&first, others)) = on_joint.split_first() else {
            return Err(invalid(what, "the joint carries no body to hold the identified inertia"));
        };
        let joint_from_body = model.body_frame_in_joint_frame(&bodies[first]);
        let body_from_joint = joint_from_body.inverse();
        let body = &mut bodies[first];
        body.inertia = lumped.expressed_in(&body_from_joint);
        if rho > 0.0 {
            body.volume = rho_v / rho;
            let b = if rho_v > 0.0 { rho_vb / rho_v } else { com };
            body.center_of_buoyancy = (body_from_joint * nalgebra::Point3::from(b)).coords;
        }
        for &k in others {
            let shell = &mut bodies[k];
            shell.inertia = Inertia::new(0.0, Vector3::zeros(), Matrix3::zeros());
            if rho > 0.0 {
                shell.volume = 0.0;
            }
        }
    }
    let first = PER_JOINT * n;
    let hydro: Vec<usize> = hydro_bodies(model).map(|(k, _)| k).collect();
    for (slot, k) in hydro.into_iter().enumerate() {
        let c = &pi[first + PER_CYLINDER * slot..first + PER_CYLINDER * (slot + 1)];
        let h = bodies[k].hydrodynamics.as_mut().expect("hydro_bodies keeps bodies with a cylinder");
        (h.drag_normal, h.drag_axial, h.drag_linear, h.added_mass) = (c[0], c[1], c[2], c[3]);
    }
    let mut env = model.environment().clone();
    env.payload = None;
    env.friction_enabled = true;
    env.armature_enabled = true;
    for j in 0..n {
        let block = &pi[PER_JOINT * j..PER_JOINT * (j + 1)];
        env.friction[j].coulomb = block[FRICTION];
        env.friction[j].viscous = block[FRICTION + 1];
        env.armature[j] = block[FRICTION + 2];
    }
    model.clone().with_bodies(bodies)?.with_environment(env)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets;

    #[test]
    fn layout_names_and_count_agree() {
        let model = presets::bravo7().unwrap();
        let layout = parameter_layout(&model);
        assert_eq!(layout.len(), parameter_count(&model));
        assert_eq!(layout.len(), 17 * 6 + 4 * 7);
        assert_eq!(layout[0].name, "m1");
        assert_eq!(layout[PER_JOINT + 5].name, "Ixy2");
        assert_eq!(layout[PER_JOINT * 5 + FRICTION].name, "Fc6");
        assert_eq!(layout[PER_JOINT * 6].name, "CD[link 1]");
        assert_eq!(parameters(&model).len(), layout.len());
    }
}
