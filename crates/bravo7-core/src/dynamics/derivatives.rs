//! Analytic derivatives of the dynamics with everything they contain: `∂τ/∂q`, `∂τ/∂q̇` of inverse
//! dynamics, `∂q̈/∂q`, `∂q̈/∂q̇`, `M⁻¹` of forward dynamics, and `∂g/∂q` of the holding torque.
//!
//! **Method.** The chain rule applied by hand, line by line, to RNEA in the joint frames
//! (`rnea.rs`): a forward-mode recursion carrying, for one joint at a time and its two coordinates
//! `q_k`, `q̇_k` side by side (two lanes, `crate::lanes`), the derivative of every body's velocity,
//! acceleration, gravity and current (in its own frame) down the chain, the derivative of each
//! body's force (its inertia, and in a fluid its buoyancy, added mass and the drag of its cylinders
//! at both Gauss points, relative to the current) and the derivative of the forces carried back up.
//! It is recursive and exact (no finite differences, no tape); a derivative with respect to `q_k`
//! or `q̇_k` is zero on the bodies before joint `k`, so the sweeps cost `n (n + 1) / 2` body updates
//! down and as many up, and the rows before `k` are dot products of the earlier joints' axes (in
//! frame `k`) with the force at joint `k`.
//!
//! Why not Carpentier & Mansard (RSS 2018) or IDSVA (Singh, Russell & Wensing 2022): both are
//! closed forms for rigid bodies, whose force is `I a + v ×* I v` in world axes. Here a body's force
//! also holds buoyancy (pose dependent), the added mass's rank-1 lines and quadratic drag of the
//! velocity relative to a current at the Gauss points: their derivatives are small local Jacobians
//! that a joint-frame recursion applies where the force is computed, with the cylinders' geometry
//! constant in those frames. Pinocchio holds external forces constant in its derivatives, which is
//! wrong for a fluid's forces; this recursion differentiates them.
//!
//! **Conventions.** `q` lives in `ℝⁿ` (no wrapping), so the tangent space is `ℝⁿ` and
//! `(∂τ/∂q)[(i, k)] = ∂τ_i/∂q_k`: row `i` is the torque of joint `i`, column `k` the coordinate it
//! is differentiated by, as Pinocchio's `dtau_dq`. Friction (smooth Coulomb and viscous) and armature
//! are joint-side and included.
//!
//! **External wrenches** ([`rnea_derivatives_with_wrenches`], [`aba_derivatives_with_wrenches`]):
//! the wrenches of [`super::rnea_with_wrenches`] are held constant in WORLD axes, at points fixed on
//! their bodies (link-frame origins, the tool origin). Their torque is `−S_iᵀ F` summed over the
//! bodies from `i` on, `F = [f; p × f + m]` the wrench at the world origin, so by the chain rule
//! `∂τ_i/∂q_k = −(S_k × S_i)ᵀ F` (`k < i`: joint `k` turns axis `i`) `− S_iᵀ [0; ṗ_k × f]` (`ṗ_k`:
//! the point's velocity for `q̇_k = 1`, zero past the wrench's body) — `−(∂J/∂q_k)ᵀ w` in Jacobian
//! terms. Pinocchio's `fext` is held constant in the joint's LOCAL frame instead (it turns with the
//! body), so its `∂τ/∂q` is this one plus `−J_pᵀ [ω_k × f; ω_k × m]` in column `k` for each wrench
//! and joint `k` up to its body (`J_p` the Jacobian of its point). `∂τ/∂q̇` gains nothing. Added
//! after the recursion, in world axes on the joint frames its placements compose: `O(n²)` for all
//! of them.
//!
//! No call allocates: every matrix lives in the [`Data`] workspace.

use nalgebra::{DMatrix, IsometryMatrix3, Matrix3, Rotation3, Vector3, Vector6};

use super::fluid::lift_force;
use super::placements::{force_to_parent, joint_component, joint_placements};
use super::world::{check, check_wrenches, wrench_point};
use crate::data::{BodyMotion, CylinderNominal, Data};
use crate::error::{check_result, Result};
use crate::lanes::{Lanes, Pair3, PairForce};
use crate::model::derived::Cylinder;
use crate::model::{JointKind, Model};
use crate::spatial::{cross_force, motion_subspace};

/// `−z × x`: the derivative of `Rz(θ)ᵀ x` by `θ`, for a vector `x` already in the rotated frame.
#[inline(always)]
fn minus_z_cross(x: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(x.y, -x.x, 0.0)
}

/// `z × x`.
#[inline(always)]
fn z_cross(x: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-x.y, x.x, 0.0)
}

#[inline(always)]
fn six(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

impl BodyMotion {
    /// The motion carried into the child frame placed at (`r`, `p`) in this one: `ω' = Rᵀ ω`,
    /// `v' = Rᵀ (v + ω × p)`, the same for the accelerations, free vectors rotated. Linear. The free
    /// vectors are read only in a fluid (gravity otherwise rides in the base acceleration) and the
    /// current only when it flows: `carried` skips the rotations nobody reads (zeros stay zeros).
    #[inline(always)]
    fn in_child(&self, r: &Matrix3<f64>, p: &Vector3<f64>, carried: Carried) -> BodyMotion {
        BodyMotion {
            w: r.tr_mul(&self.w),
            lin: r.tr_mul(&(self.lin + self.w.cross(p))),
            dw: r.tr_mul(&self.dw),
            dlin: r.tr_mul(&(self.dlin + self.dw.cross(p))),
            g: if carried.gravity { r.tr_mul(&self.g) } else { self.g },
            cur: if carried.current { r.tr_mul(&self.cur) } else { self.cur },
        }
    }

    /// The derivative of this (child-frame) motion by the joint coordinate of its placement, before
    /// the joint's own motion is added: a revolute joint turns the frame about its `z` (every vector
    /// gets `−z × x`); a prismatic one slides its origin along `z` (`v' += ω' × z`, the same for the
    /// acceleration; free vectors unchanged).
    #[inline(always)]
    fn placement_derivative(&self, kind: JointKind) -> BodyMotion {
        match kind {
            JointKind::Revolute => BodyMotion {
                w: minus_z_cross(&self.w),
                lin: minus_z_cross(&self.lin),
                dw: minus_z_cross(&self.dw),
                dlin: minus_z_cross(&self.dlin),
                g: minus_z_cross(&self.g),
                cur: minus_z_cross(&self.cur),
            },
            JointKind::Prismatic => BodyMotion { lin: minus_z_cross(&self.w), dlin: minus_z_cross(&self.dw), ..BodyMotion::default() },
        }
    }

    /// Adds the joint's own motion (`S q̇`, `S q̈` and the velocity product `v × S q̇`), `S` along
    /// the frame's `z`: the joint-frame RNEA's update.
    #[inline(always)]
    fn with_joint(&self, kind: JointKind, qd: f64, qdd: f64) -> BodyMotion {
        let mut m = *self;
        match kind {
            JointKind::Revolute => {
                m.dlin += Vector3::new(self.lin.y, -self.lin.x, 0.0) * qd;
                m.dw += Vector3::new(self.w.y * qd, -self.w.x * qd, qdd);
                m.w.z += qd;
            }
            JointKind::Prismatic => {
                m.dlin += Vector3::new(self.w.y * qd, -self.w.x * qd, qdd);
                m.lin.z += qd;
            }
        }
        m
    }

    /// The derivative of [`Self::with_joint`] for a derivative `d` of `self` and `dqd` of `q̇`
    /// (`q̈` held): the velocity product is bilinear in the motion and `q̇`.
    #[inline(always)]
    fn with_joint_derivative(&self, d: &BodyMotion, kind: JointKind, qd: f64, dqd: f64) -> BodyMotion {
        let mut m = *d;
        match kind {
            JointKind::Revolute => {
                m.dlin += Vector3::new(d.lin.y, -d.lin.x, 0.0) * qd + Vector3::new(self.lin.y, -self.lin.x, 0.0) * dqd;
                m.dw += Vector3::new(d.w.y, -d.w.x, 0.0) * qd + Vector3::new(self.w.y, -self.w.x, 0.0) * dqd;
                m.w.z += dqd;
            }
            JointKind::Prismatic => {
                m.dlin += Vector3::new(d.w.y, -d.w.x, 0.0) * qd + Vector3::new(self.w.y, -self.w.x, 0.0) * dqd;
                m.lin.z += dqd;
            }
        }
        m
    }

    /// [`Self::with_joint_derivative`] with `dqd = 0` (every column past its own joint).
    #[inline(always)]
    fn with_joint_tangent(d: &BodyMotion, kind: JointKind, qd: f64) -> BodyMotion {
        let mut m = *d;
        match kind {
            JointKind::Revolute => {
                m.dlin += Vector3::new(d.lin.y, -d.lin.x, 0.0) * qd;
                m.dw += Vector3::new(d.w.y, -d.w.x, 0.0) * qd;
            }
            JointKind::Prismatic => m.dlin += Vector3::new(d.w.y, -d.w.x, 0.0) * qd,
        }
        m
    }

    #[inline(always)]
    fn velocity(&self) -> Vector6<f64> {
        six(&self.lin, &self.w)
    }

    #[inline(always)]
    fn acceleration(&self) -> Vector6<f64> {
        six(&self.dlin, &self.dw)
    }
}

/// Which free vectors [`BodyMotion::in_child`] carries: gravity in a fluid, the current when it flows.
#[derive(Debug, Clone, Copy)]
struct Carried {
    gravity: bool,
    current: bool,
}

impl Carried {
    fn of(model: &Model) -> Carried {
        let dyn_ = model.dynamics();
        Carried { gravity: dyn_.water, current: dyn_.flowing }
    }
}

/// Which of the environment's forces a pass includes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Forces {
    /// Everything the model holds.
    All,
    /// Without the current (the holding torque `g(q)`: gravity and buoyancy, still water).
    StillWater,
    /// Without gravity, buoyancy and the current: `rnea(q, 0, w)` is then `M(q) w`.
    InertialOnly,
}

/// Body `i`'s force in its frame for its motion `m` and `iv = I v`: `I a + v ×* I v` with the rods'
/// added mass in `I`, and in a fluid the lift (buoyancy and the rods' corrections) and each
/// cylinder's lines and drag — what `rnea_joint_frames` computes, one cylinder at a time.
#[inline(always)]
fn body_force(model: &Model, i: usize, m: &BodyMotion, iv: &Vector6<f64>) -> Vector6<f64> {
    let dyn_ = model.dynamics();
    let jd = &dyn_.joints[i];
    let inertia = super::inertial_inertia(jd);
    let mut f = inertia.mul(&m.acceleration()) + cross_force(&m.velocity(), iv);
    if dyn_.water {
        f += lift_force(model, jd, &m.g, &jd.lift_moment, &m.cur, &jd.rod_h, &m.w);
        let (start, end) = dyn_.cylinder_ranges[i];
        for cyl in &dyn_.cylinders[start..end] {
            f += cylinder_force(cyl, m);
        }
    }
    f
}

/// A cylinder's lines (the added mass's rank-1 part) and drag, in its joint frame, about the frame's
/// origin: the expression of `fluid::cylinder_forces` for one cylinder (see `fluid::add_fluid_forces`
/// for its derivation).
#[inline(always)]
fn cylinder_force(cyl: &Cylinder, m: &BodyMotion) -> Vector6<f64> {
    let (c, u, s) = (&cyl.center, &cyl.axis, cyl.gauss_offset);
    let vc = m.lin - m.cur + m.w.cross(c);
    let along = u.dot(&vc);
    let vn = vc - u * along;
    let k = u.dot(&(m.dlin + m.g + m.dw.cross(c)));
    let wu = m.w.cross(u);
    let (n_plus, n_minus) = (vn + wu * s, vn - wu * s);
    let d_plus = n_plus * (cyl.linear + cyl.quadratic_normal * n_plus.norm());
    let d_minus = n_minus * (cyl.linear + cyl.quadratic_normal * n_minus.norm());
    let m_along = cyl.added_mass * along;
    let at_c = d_plus + d_minus + u * (2.0 * cyl.quadratic_axial * along * along.abs() - cyl.added_mass * k) - wu * m_along;
    let moment = c.cross(&at_c) + u.cross(&((d_plus - d_minus) * s + vn * m_along));
    six(&at_c, &moment)
}

/// The derivatives by `q_k` (lane 0) and `q̇_k` (lane 1) of a body's motion, side by side (see
/// [`crate::lanes`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct MotionPair {
    w: Pair3,
    lin: Pair3,
    dw: Pair3,
    dlin: Pair3,
    g: Pair3,
    cur: Pair3,
}

impl MotionPair {
    /// Sets lane `l` to `m`.
    #[inline(always)]
    fn set_lane(&mut self, l: usize, m: &BodyMotion) {
        self.w.set_lane(l, &m.w);
        self.lin.set_lane(l, &m.lin);
        self.dw.set_lane(l, &m.dw);
        self.dlin.set_lane(l, &m.dlin);
        self.g.set_lane(l, &m.g);
        self.cur.set_lane(l, &m.cur);
    }

    /// [`BodyMotion::in_child`] in each lane.
    #[inline(always)]
    fn in_child(&self, r: &Matrix3<f64>, p: &Vector3<f64>, carried: Carried) -> MotionPair {
        MotionPair {
            w: self.w.rotated_back(r),
            lin: self.lin.add(&self.w.cross(p)).rotated_back(r),
            dw: self.dw.rotated_back(r),
            dlin: self.dlin.add(&self.dw.cross(p)).rotated_back(r),
            g: if carried.gravity { self.g.rotated_back(r) } else { self.g },
            cur: if carried.current { self.cur.rotated_back(r) } else { self.cur },
        }
    }

    /// [`BodyMotion::with_joint_tangent`] in each lane (`x + (x.y, −x.x, 0) q̇ = x − (z × x) q̇`).
    #[inline(always)]
    fn with_joint(&self, kind: JointKind, qd: f64) -> MotionPair {
        let mut m = *self;
        match kind {
            JointKind::Revolute => {
                m.dlin = m.dlin.sub(&self.lin.z_cross().scale(qd));
                m.dw = m.dw.sub(&self.w.z_cross().scale(qd));
            }
            JointKind::Prismatic => m.dlin = m.dlin.sub(&self.w.z_cross().scale(qd)),
        }
        m
    }
}

#[inline(always)]
fn lanes(f: impl Fn(usize) -> f64) -> Lanes {
    [f(0), f(1)]
}

/// The derivatives of [`body_force`] in both lanes of `d`, derivatives of the motion `m`
/// (`iv = I v` and the cylinders' nominal parts kept by the nominal pass): `I a' + v' ×* I v +
/// v ×* I v'`, and in a fluid the lift's and the cylinders' derivatives.
#[inline(always)]
fn body_force_pair(model: &Model, i: usize, m: &BodyMotion, iv: &Vector6<f64>, cylinders: &[CylinderNominal], d: &MotionPair) -> PairForce {
    let dyn_ = model.dynamics();
    let jd = &dyn_.joints[i];
    let (mass, h, i_o) = (jd.inertial_mass, &jd.inertial_h, &jd.inertial_i);
    let (big_f, big_n) = (iv.fixed_rows::<3>(0).into_owned(), iv.fixed_rows::<3>(3).into_owned());
    // I x = [m x_v − h × x_ω; I_O x_ω + h × x_v], for the acceleration and the velocity.
    let ia_f = d.dlin.scale(mass).sub(&d.dw.crossed_by(h));
    let ia_n = d.dw.rotated(i_o).add(&d.dlin.crossed_by(h));
    let iv_f = d.lin.scale(mass).sub(&d.w.crossed_by(h));
    let iv_n = d.w.rotated(i_o).add(&d.lin.crossed_by(h));
    // v ×* f = [ω × F; v × F + ω × n].
    let mut force = ia_f.add(&d.w.cross(&big_f)).add(&iv_f.crossed_by(&m.w));
    let mut moment = ia_n.add(&d.lin.cross(&big_f).add(&d.w.cross(&big_n))).add(&iv_f.crossed_by(&m.lin).add(&iv_n.crossed_by(&m.w)));
    if dyn_.water {
        // The lift is linear in g; its current term −m (ω × c), −h × (ω × c) bilinear in ω and c.
        force = force.add(&d.g.scale(jd.lift_mass));
        moment = moment.add(&d.g.crossed_by(&jd.lift_moment));
        if dyn_.flowing {
            let dwc = d.w.cross(&m.cur).add(&d.cur.crossed_by(&m.w));
            force = force.sub(&dwc.scale(jd.rod_mass));
            moment = moment.sub(&dwc.crossed_by(&jd.rod_h));
        }
        let mut f = PairForce { force, moment };
        let (start, end) = dyn_.cylinder_ranges[i];
        for (cyl, nominal) in dyn_.cylinders[start..end].iter().zip(&cylinders[start..end]) {
            f = f.add(&cylinder_force_pair(cyl, nominal, d));
        }
        return f;
    }
    PairForce { force, moment }
}

/// The derivative of the drag `n (b + c |n|)` is `dn (b + c |n|) + c n (n · dn) / |n|`: returns the
/// scale `b + c |n|` and the vector `c n / |n|` (zero at `n = 0`: the drag is continuously
/// differentiable), computed once for both lanes.
#[inline(always)]
fn drag_slope(n: &Vector3<f64>, linear: f64, quadratic: f64) -> (f64, Vector3<f64>) {
    let norm = n.norm();
    let along = if norm > 0.0 { n * (quadratic / norm) } else { Vector3::zeros() };
    (linear + quadratic * norm, along)
}

impl CylinderNominal {
    #[inline(always)]
    fn new(cyl: &Cylinder, m: &BodyMotion) -> CylinderNominal {
        let (c, u, s) = (&cyl.center, &cyl.axis, cyl.gauss_offset);
        let vc = m.lin - m.cur + m.w.cross(c);
        let along = u.dot(&vc);
        let vn = vc - u * along;
        let wu = m.w.cross(u);
        let (n_plus, n_minus) = (vn + wu * s, vn - wu * s);
        let (scale_plus, slope_plus) = drag_slope(&n_plus, cyl.linear, cyl.quadratic_normal);
        let (scale_minus, slope_minus) = drag_slope(&n_minus, cyl.linear, cyl.quadratic_normal);
        CylinderNominal {
            vn,
            wu,
            n_plus,
            n_minus,
            slope_plus,
            slope_minus,
            scale_plus,
            scale_minus,
            m_along: cyl.added_mass * along,
            // d(α|α|) = 2|α| dα.
            axial: 4.0 * cyl.quadratic_axial * along.abs(),
        }
    }
}

/// The derivatives of [`cylinder_force`] in both lanes of `d`, on the cylinder's nominal part.
#[inline(always)]
fn cylinder_force_pair(cyl: &Cylinder, nominal: &CylinderNominal, d: &MotionPair) -> PairForce {
    let (c, u, s) = (&cyl.center, &cyl.axis, cyl.gauss_offset);
    let CylinderNominal { vn, wu, n_plus, n_minus, slope_plus, slope_minus, scale_plus, scale_minus, m_along, axial } = *nominal;
    let m_a = cyl.added_mass;
    let dvc = d.lin.sub(&d.cur).add(&d.w.cross(c));
    let dalong = dvc.dot(u);
    let dvn = dvc.sub(&Pair3::times(u, &dalong));
    let dk = d.dlin.add(&d.g).add(&d.dw.cross(c)).dot(u);
    let dwu = d.w.cross(u);
    let (dn_plus, dn_minus) = (dvn.add(&dwu.scale(s)), dvn.sub(&dwu.scale(s)));
    let dd_plus = dn_plus.scale(scale_plus).add(&Pair3::times(&slope_plus, &dn_plus.dot(&n_plus)));
    let dd_minus = dn_minus.scale(scale_minus).add(&Pair3::times(&slope_minus, &dn_minus.dot(&n_minus)));
    let dm_along = lanes(|l| m_a * dalong[l]);
    let axial_force = Pair3::times(u, &lanes(|l| axial * dalong[l] - m_a * dk[l]));
    let dat_c = dd_plus.add(&dd_minus).add(&axial_force).sub(&dwu.scale(m_along)).sub(&Pair3::times(&wu, &dm_along));
    let couple = dd_plus.sub(&dd_minus).scale(s).add(&dvn.scale(m_along)).add(&Pair3::times(&vn, &dm_along));
    PairForce { force: dat_c, moment: dat_c.crossed_by(c).add(&couple.crossed_by(u)) }
}

/// The nominal pass: RNEA in the joint frames at (`q`, `v`, `a`) with `forces`, recording each body's
/// motion before (`pre`) and after (`post`) its joint's own motion, `I v` (`iv`) and the force each
/// joint carries (`total`, its frame); the torques into `data.dyn_.tau`. `q`, `v`, `a` must be checked.
fn nominal_pass(model: &Model, data: &mut Data, q: &[f64], v: &[f64], a: &[f64], forces: Forces) {
    let n = model.dof();
    let joints = model.joints();
    let dyn_ = model.dynamics();
    let carried = Carried::of(model);
    let (dd, dv) = (&mut data.dyn_, &mut data.deriv);
    joint_placements(model, q, &mut dd.xr, &mut dd.xp);
    let gravity = if forces == Forces::InertialOnly { Vector3::zeros() } else { dyn_.gravity };
    let current = if forces == Forces::All && dyn_.flowing { dyn_.current } else { Vector3::zeros() };
    let g0 = dd.xr[0].tr_mul(&gravity);
    // In air gravity is only the base acceleration: the free vector stays zero, never carried.
    let free_g = if carried.gravity { g0 } else { Vector3::zeros() };
    let mut m = BodyMotion { g: free_g, cur: dd.xr[0].tr_mul(&current), dlin: -g0, ..BodyMotion::default() };
    for i in 0..n {
        if i > 0 {
            m = m.in_child(&dd.xr[i], &dd.xp[i], carried);
        }
        dv.pre[i] = m;
        m = m.with_joint(joints[i].kind, v[i], a[i]);
        dv.post[i] = m;
        let iv = super::inertial_inertia(&dyn_.joints[i]).mul(&m.velocity());
        dv.iv[i] = iv;
        dd.f[i] = body_force(model, i, &m, &iv);
        if dyn_.water {
            let (start, end) = dyn_.cylinder_ranges[i];
            for (cyl, nominal) in dyn_.cylinders[start..end].iter().zip(&mut dv.cylinders[start..end]) {
                *nominal = CylinderNominal::new(cyl, &m);
            }
        }
    }
    let mut f = Vector6::zeros();
    for i in (0..n).rev() {
        if i + 1 < n {
            f = force_to_parent(&dd.xr[i + 1], &dd.xp[i + 1], &f);
        }
        f += dd.f[i];
        dv.total[i] = f;
        let jd = &dyn_.joints[i];
        dd.tau[i] = joint_component(joints[i].kind, &f) + jd.friction.torque(v[i]) + jd.armature * a[i];
    }
}

/// Joint `kind`'s axis in its own frame, as a motion `[linear; angular]`.
#[inline(always)]
fn joint_axis(kind: JointKind) -> Vector6<f64> {
    match kind {
        JointKind::Revolute => Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, 1.0),
        JointKind::Prismatic => Vector6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
    }
}

/// Every joint's axis in the frames after it, `data.deriv.axes[k n + i]` = joint `i`'s axis in frame
/// `k` (`i ≤ k`), on the nominal pass's placements: the motion transform `ω' = Rᵀ ω`,
/// `v' = Rᵀ (v + ω × p)`, one placement at a time.
fn joint_axes(model: &Model, data: &mut Data) {
    let n = model.dof();
    let joints = model.joints();
    let (dd, axes) = (&data.dyn_, &mut data.deriv.axes);
    for k in 0..n {
        for i in 0..k {
            let a = axes[(k - 1) * n + i];
            let (lin, ang) = (a.fixed_rows::<3>(0).into_owned(), a.fixed_rows::<3>(3).into_owned());
            let (r, p) = (&dd.xr[k], &dd.xp[k]);
            axes[k * n + i] = six(&r.tr_mul(&(lin + ang.cross(p))), &r.tr_mul(&ang));
        }
        axes[k * n + k] = joint_axis(joints[k].kind);
    }
}

/// Column `k` of `∂τ/∂q` and, if `velocities`, of `∂τ/∂q̇`, after [`nominal_pass`] and
/// [`joint_axes`]: the derivatives by `q_k` and `q̇_k` carried side by side (both vanish before
/// joint `k`; see [`crate::lanes`]) down the bodies from `k` and back up to joint `k`; the rows
/// before `k` are the force at joint `k` (with, for `q_k`, the derivative of its placement) through
/// the joint axes in frame `k`: `S_iᵀ X*_{i←k} f = (X_{k←i} S_i)ᵀ f`.
#[inline(always)]
fn column_sweeps(model: &Model, data: &mut Data, v: &[f64], k: usize, velocities: bool) {
    let n = model.dof();
    let joints = model.joints();
    let dyn_ = model.dynamics();
    let carried = Carried::of(model);
    let (dd, dv) = (&data.dyn_, &mut data.deriv);
    // Forward: the bodies from k on. At k, q_k turns (or slides) the frame; q̇_k adds to its motion.
    let pre = &dv.pre[k];
    let kind = joints[k].kind;
    let mut d = MotionPair::default();
    d.set_lane(0, &BodyMotion::with_joint_tangent(&pre.placement_derivative(kind), kind, v[k]));
    d.set_lane(1, &pre.with_joint_derivative(&BodyMotion::default(), kind, v[k], 1.0));
    dv.df[k] = body_force_pair(model, k, &dv.post[k], &dv.iv[k], &dv.cylinders, &d);
    for i in k + 1..n {
        d = d.in_child(&dd.xr[i], &dd.xp[i], carried).with_joint(joints[i].kind, v[i]);
        dv.df[i] = body_force_pair(model, i, &dv.post[i], &dv.iv[i], &dv.cylinders, &d);
    }
    // Backward: the forces' derivatives carried up to joint k.
    let mut df = PairForce::default();
    let (dq, dqd) = (dv.dtau_dq.as_mut_slice(), dv.dtau_dv.as_mut_slice());
    let component = |kind: JointKind, f: &PairForce| match kind {
        JointKind::Revolute => f.moment.0[2],
        JointKind::Prismatic => f.force.0[2],
    };
    for i in (k..n).rev() {
        if i + 1 < n {
            df = df.carried_to_parent(&dd.xr[i + 1], &dd.xp[i + 1]);
        }
        df = df.add(&dv.df[i]);
        let c = component(joints[i].kind, &df);
        dq[k * n + i] = c[0];
        if velocities {
            dqd[k * n + i] = c[1];
        }
    }
    if velocities {
        dqd[k * n + k] += dyn_.joints[k].friction.damping(v[k]);
    }
    if k > 0 {
        // Turning joint k's frame (or sliding it) turns the force it carries, seen from before it.
        let total = &dv.total[k];
        let (force, moment) = (total.fixed_rows::<3>(0).into_owned(), total.fixed_rows::<3>(3).into_owned());
        let turned = match kind {
            JointKind::Revolute => six(&z_cross(&force), &z_cross(&moment)),
            JointKind::Prismatic => six(&Vector3::zeros(), &z_cross(&force)),
        };
        df.set_lane(0, &(df.lane(0) + turned));
        for i in 0..k {
            let c = df.dot(&dv.axes[k * n + i]);
            dq[k * n + i] = c[0];
            if velocities {
                dqd[k * n + i] = c[1];
            }
        }
    }
}

/// `∂τ/∂q` into `data.deriv.dtau_dq` and, if `velocities`, `∂τ/∂q̇` into `data.deriv.dtau_dv`, at the
/// state of the last [`nominal_pass`].
fn derivative_matrices(model: &Model, data: &mut Data, v: &[f64], velocities: bool) {
    joint_axes(model, data);
    for k in 0..model.dof() {
        column_sweeps(model, data, v, k, velocities);
    }
}

/// The derivatives of inverse dynamics ([`super::rnea`]) at one state, borrowed from the workspace.
#[derive(Debug)]
pub struct RneaDerivatives<'d> {
    /// `∂τ/∂q`, `dof × dof`: `[(i, k)] = ∂τ_i/∂q_k` (N·m/rad; N/m, N·m/m, N/rad for prismatic rows or
    /// columns).
    pub dtau_dq: &'d DMatrix<f64>,
    /// `∂τ/∂q̇`, `dof × dof` (N·m·s/rad): the Coriolis and centrifugal terms' derivative, the drag's
    /// and the friction's (`∂τ_f/∂q̇` on the diagonal).
    pub dtau_dv: &'d DMatrix<f64>,
    /// `∂τ/∂q̈ = M(q)`, the mass matrix with added mass and armature ([`super::mass_matrix`]).
    pub mass: &'d DMatrix<f64>,
}

/// `(∂τ/∂q, ∂τ/∂q̇, M)` of [`super::rnea`] at positions `q`, velocities `v` and accelerations `a`
/// (`dof` each; rad, rad/s, rad/s²), everything in the model's environment differentiated: gravity,
/// buoyancy, added mass, drag in a current, the payload, friction and armature. With external
/// wrenches: [`rnea_derivatives_with_wrenches`]. No allocation.
pub fn rnea_derivatives<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], a: &[f64]) -> Result<RneaDerivatives<'d>> {
    check_inputs(model, data, q, v, a, "qdd")?;
    nominal_pass(model, data, q, v, a, Forces::All);
    derivative_matrices(model, data, v, true);
    check_result("rnea_derivatives", "q, qd, qdd", data.deriv.dtau_dq.as_slice())?;
    check_result("rnea_derivatives", "q, qd, qdd", data.deriv.dtau_dv.as_slice())?;
    // The mass matrix on the nominal pass's placements (no second sine and cosine).
    super::crba::mass_matrix_on_placements(model, &mut data.dyn_);
    check_result("mass_matrix", "q", data.dyn_.mass.as_slice())?;
    Ok(RneaDerivatives { dtau_dq: &data.deriv.dtau_dq, dtau_dv: &data.deriv.dtau_dv, mass: &data.dyn_.mass })
}

/// [`rnea_derivatives`] of [`super::rnea_with_wrenches`]: `fext` holds `dof + 1` wrenches
/// `[force; torque]` (N, N·m) in world axes, the first `dof` at the origins of link frames
/// {1}..{dof}, the last at the tool origin, each held constant in WORLD axes while its point moves
/// with its body (see the module's documentation for the derivation; Pinocchio's `fext` is held in
/// the joint's local frame instead). `∂τ/∂q` gains `−Σ (∂J/∂q_k)ᵀ w`; `∂τ/∂q̇` and `M` are
/// unchanged. No allocation.
pub fn rnea_derivatives_with_wrenches<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    fext: &[Vector6<f64>],
) -> Result<RneaDerivatives<'d>> {
    // The call without wrenches, untouched (and as fast as before), then their terms: the inputs
    // are checked in rnea_with_wrenches' order, q, qd, qdd, then f_ext.
    rnea_derivatives(model, data, q, v, a)?;
    check_wrenches(model, fext)?;
    add_wrench_terms(model, data, fext);
    check_result("rnea_derivatives", "q, qd, qdd, f_ext", data.deriv.dtau_dq.as_slice())?;
    Ok(RneaDerivatives { dtau_dq: &data.deriv.dtau_dq, dtau_dv: &data.deriv.dtau_dv, mass: &data.dyn_.mass })
}

/// Adds the external wrenches `fext` (checked by the caller) to the torques in `data.dyn_.tau` and their
/// derivative to `data.deriv.dtau_dq`, after the nominal pass at `q`: the joint frames and the tool
/// in world axes composed from its placements into `data` (as forward kinematics would leave them),
/// the world motion subspaces in `data.dyn_.s`. With `F` the wrenches at the world origin on the bodies from `b`
/// on, and, over their points `p` and forces `f`, `Σf`, `P = Σ p fᵀ`, `c = Σ p·f` (suffix sums,
/// tip to base): `τ_b −= S_bᵀ F`; for `k < i`, `∂τ_i/∂q_k −= (S_k × S_i)ᵀ F_(i)`; and for all
/// `i`, `k`, `∂τ_i/∂q_k −= ω_iᵀ u_k` on the suffix from `max(i, k)`, where
/// `u_k = Σ ṗ_k × f = v_k × Σf + (P − c E) ω_k` (`(ω × p) × f = p (f·ω) − ω (f·p)`), `S_k = [v_k; ω_k]`.
fn add_wrench_terms(model: &Model, data: &mut Data, fext: &[Vector6<f64>]) {
    let n = model.dof();
    // The joint frames in world axes from the nominal pass's placements (no second sine and
    // cosine): what forward kinematics would write, to rounding.
    let (mut r, mut o) = (data.dyn_.xr[0], data.dyn_.xp[0]);
    for (i, joint) in model.joints().iter().enumerate() {
        if i > 0 {
            o += r * data.dyn_.xp[i];
            r *= data.dyn_.xr[i];
        }
        let frame = IsometryMatrix3::from_parts(o.into(), Rotation3::from_matrix_unchecked(r));
        data.dyn_.s[i] = motion_subspace(joint.kind, &frame);
        data.joint_frames[i] = frame;
    }
    data.tool = data.joint_frames[n - 1] * model.tool_offset();
    let (mut total, mut force, mut moments, mut dot) = (Vector6::zeros(), Vector3::zeros(), Matrix3::zeros(), 0.0);
    let angular = |s: &Vector6<f64>| s.fixed_rows::<3>(3).into_owned();
    for b in (0..n).rev() {
        // The wrenches on body b: its link frame's, and on the last body the tool's.
        for k in if b + 1 == n { b..n + 1 } else { b..b + 1 } {
            let (_, p) = wrench_point(model, data, k);
            let w = &fext[k];
            let f = Vector3::new(w[0], w[1], w[2]);
            let m = p.cross(&f) + Vector3::new(w[3], w[4], w[5]);
            total += six(&f, &m);
            force += f;
            moments += p * f.transpose();
            dot += p.dot(&f);
        }
        let s = &data.dyn_.s;
        data.dyn_.tau[b] -= s[b].dot(&total);
        let dq = data.deriv.dtau_dq.as_mut_slice();
        // Row b, columns k < b: both terms are dot products with S_k of one vector of row b,
        // (S_k × S_b)ᵀ F = S_kᵀ (S_b ×* F) and ω_bᵀ u_k = v_kᵀ (Σf × ω_b) + ω_kᵀ (Pᵀ − c E) ω_b.
        let (v_b, w_b) = (s[b].fixed_rows::<3>(0).into_owned(), angular(&s[b]));
        let row = cross_force(&s[b], &total) + six(&force.cross(&w_b), &(moments.tr_mul(&w_b) - w_b * dot));
        for k in 0..b {
            dq[k * n + b] -= s[k].dot(&row);
        }
        // Column b, rows i ≤ b (the suffix from b is theirs): ω_iᵀ u_b.
        let u_b = v_b.cross(&force) + moments * w_b - w_b * dot;
        for i in 0..=b {
            dq[b * n + i] -= angular(&s[i]).dot(&u_b);
        }
    }
}

fn check_inputs(model: &Model, data: &Data, q: &[f64], v: &[f64], a: &[f64], a_name: &'static str) -> Result<()> {
    data.check_model(model)?;
    model.check_q("q", q)?;
    check(model, "qd", v)?;
    check(model, a_name, a)?;
    if model.dynamics().water {
        data.check_cylinders(model)?;
    }
    Ok(())
}

/// `∂g/∂q` (`dof × dof`) of the holding torque [`super::gravity_torque`] (gravity and buoyancy, in
/// still water): the stiffness of the potential, symmetric. No allocation.
pub fn gravity_derivatives<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>> {
    super::with_zeros(data, |data, zeros| {
        check_inputs(model, data, q, zeros, zeros, "qdd")?;
        nominal_pass(model, data, q, zeros, zeros, Forces::StillWater);
        derivative_matrices(model, data, zeros, false);
        Ok(())
    })?;
    check_result("gravity_derivatives", "q", data.deriv.dtau_dq.as_slice())?;
    Ok(&data.deriv.dtau_dq)
}

/// `∂τ/∂q` and `∂τ/∂q̇` of `rnea(q, q̇, 0)` (the nonlinear effects, friction included) into
/// `data.deriv.dtau_dq` and `dtau_dv`, without the mass matrix [`rnea_derivatives`] adds: what the
/// friction-implicit step's linearisation needs.
pub(crate) fn nonlinear_effects_derivatives(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<()> {
    super::with_zeros(data, |data, zeros| {
        check_inputs(model, data, q, v, zeros, "qdd")?;
        nominal_pass(model, data, q, v, zeros, Forces::All);
        derivative_matrices(model, data, v, true);
        Ok(())
    })?;
    check_result("nonlinear_effects_derivatives", "q, qd", data.deriv.dtau_dq.as_slice())?;
    check_result("nonlinear_effects_derivatives", "q, qd", data.deriv.dtau_dv.as_slice())
}

/// `∂(M(q) w)/∂q` at a fixed `w` (`dof` long), `dof × dof`, into `data.deriv.dtau_dq`: the
/// derivative of `rnea(q, 0, w)` without gravity, buoyancy and the current, which is `M(q) w`.
pub(crate) fn mass_times_derivative(model: &Model, data: &mut Data, q: &[f64], w: &[f64]) -> Result<()> {
    super::with_zeros(data, |data, zeros| {
        check_inputs(model, data, q, zeros, w, "w")?;
        nominal_pass(model, data, q, zeros, w, Forces::InertialOnly);
        derivative_matrices(model, data, zeros, false);
        Ok(())
    })
}

/// `M(q)⁻¹` (`dof × dof`, symmetric) into `data.deriv.minv`, by a Cholesky factorisation of the mass
/// matrix already in `data.dyn_.mass`.
fn invert_mass_matrix(model: &Model, data: &mut Data) -> Result<()> {
    let n = model.dof();
    let dv = &mut data.deriv;
    // M is symmetric, so its column-major storage is also its row-major one.
    dv.factor.copy_from_slice(data.dyn_.mass.as_slice());
    if !crate::math::cholesky_in_place(&mut dv.factor, n) {
        return Err(crate::error::invalid(
            "mass matrix",
            "is not positive definite at this configuration (a joint whose bodies have no inertia about its axis): give the model bodies or armature",
        ));
    }
    // L⁻¹ in place (column by column: entry (i, j) needs L's row i, still intact right of j),
    // then M⁻¹ = L⁻ᵀ L⁻¹, whose entry (i, j) sums over k ≥ max(i, j) only: n³/3 multiplications
    // instead of n substitutions of n² each.
    let l = &mut dv.factor;
    for j in 0..n {
        l[j * n + j] = 1.0 / l[j * n + j];
        for i in j + 1..n {
            let row = &l[i * n..i * n + i];
            let sum: f64 = (j..i).map(|k| row[k] * l[k * n + j]).sum();
            l[i * n + j] = -sum / l[i * n + i];
        }
    }
    let minv = dv.minv.as_mut_slice();
    for j in 0..n {
        for i in 0..=j {
            let entry: f64 = (j..n).map(|k| l[k * n + i] * l[k * n + j]).sum();
            minv[j * n + i] = entry;
            minv[i * n + j] = entry;
        }
    }
    Ok(())
}

/// `out = −M⁻¹ x` (`dof × dof` each, column-major). `M⁻¹` is exactly symmetric (both triangles are
/// written with one value), so its row `i` is its contiguous column `i`: every entry is a dot
/// product of two contiguous columns summed in a register, in the generic product's order. (The
/// axpy form, down the output's column, stored and reloaded it at every step: `perf` put the
/// code `aba_derivatives` inlines at 17.5 % of its time with it, 13.7 % without.)
fn minus_minv_times(n: usize, minv: &DMatrix<f64>, x: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let (minv, x, out) = (minv.as_slice(), x.as_slice(), out.as_mut_slice());
    for (column, x) in out.chunks_exact_mut(n).zip(x.chunks_exact(n)) {
        for (o, row) in column.iter_mut().zip(minv.chunks_exact(n)) {
            *o = -row.iter().zip(x).map(|(m, x)| m * x).sum::<f64>();
        }
    }
}

/// `M(q)⁻¹` (`dof × dof`), the inverse of the mass matrix with added mass and armature. No
/// allocation.
pub fn minverse<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>> {
    super::mass_matrix(model, data, q)?;
    invert_mass_matrix(model, data)?;
    check_result("minverse", "q", data.deriv.minv.as_slice())?;
    Ok(&data.deriv.minv)
}

/// The derivatives of forward dynamics ([`super::aba`]) at one state, borrowed from the workspace.
#[derive(Debug)]
pub struct AbaDerivatives<'d> {
    /// `q̈ = aba(q, q̇, τ)` (rad/s²), `dof`.
    pub qdd: &'d nalgebra::DVector<f64>,
    /// `∂q̈/∂q`, `dof × dof` (1/s²).
    pub dqdd_dq: &'d DMatrix<f64>,
    /// `∂q̈/∂q̇`, `dof × dof` (1/s).
    pub dqdd_dv: &'d DMatrix<f64>,
    /// `∂q̈/∂τ = M(q)⁻¹`, `dof × dof`.
    pub minv: &'d DMatrix<f64>,
}

/// `(q̈, ∂q̈/∂q, ∂q̈/∂q̇, M⁻¹)` of [`super::aba`] at positions `q`, velocities `v` and torques `tau`,
/// with everything [`rnea_derivatives`] differentiates. From the identity `τ = rnea(q, q̇, q̈(q, q̇, τ))`:
/// `∂q̈/∂x = −M⁻¹ ∂τ/∂x` at `q̈`, and `∂q̈/∂τ = M⁻¹` (as Pinocchio's `computeABADerivatives`). With
/// external wrenches: [`aba_derivatives_with_wrenches`]. No allocation.
pub fn aba_derivatives<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], tau: &[f64]) -> Result<AbaDerivatives<'d>> {
    check(model, "tau", tau)?;
    super::aba(model, data, q, v, tau)?;
    let qdd = std::mem::take(&mut data.dyn_.qdd);
    let result = aba_derivatives_at(model, data, q, v, qdd.as_slice());
    data.dyn_.qdd = qdd;
    result?;
    Ok(AbaDerivatives { qdd: &data.dyn_.qdd, dqdd_dq: &data.deriv.dqdd_dq, dqdd_dv: &data.deriv.dqdd_dv, minv: &data.deriv.minv })
}

/// [`aba_derivatives`] of [`super::aba_with_wrenches`], `fext` as for
/// [`rnea_derivatives_with_wrenches`] (held constant in world axes): `∂q̈/∂q = −M⁻¹ ∂τ/∂q` with the
/// wrenches' term in `∂τ/∂q`, at `q̈ = aba_with_wrenches(q, q̇, τ, fext)`. No allocation.
pub fn aba_derivatives_with_wrenches<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    fext: &[Vector6<f64>],
) -> Result<AbaDerivatives<'d>> {
    check(model, "tau", tau)?;
    super::aba_with_wrenches(model, data, q, v, tau, fext)?;
    let qdd = std::mem::take(&mut data.dyn_.qdd);
    let result = rnea_derivatives_with_wrenches(model, data, q, v, qdd.as_slice(), fext)
        .map(|_| ())
        .and_then(|()| minus_minv_products(model, data, "q, qd, tau, f_ext"));
    data.dyn_.qdd = qdd;
    result?;
    Ok(AbaDerivatives { qdd: &data.dyn_.qdd, dqdd_dq: &data.deriv.dqdd_dq, dqdd_dv: &data.deriv.dqdd_dv, minv: &data.deriv.minv })
}

/// [`aba_derivatives`] after `q̈ = qdd` is known: RNEA's derivatives there, `M⁻¹`, the products.
fn aba_derivatives_at(model: &Model, data: &mut Data, q: &[f64], v: &[f64], qdd: &[f64]) -> Result<()> {
    rnea_derivatives(model, data, q, v, qdd)?;
    minus_minv_products(model, data, "q, qd, tau")
}

/// After RNEA's derivatives and the mass matrix at `q̈`: `M⁻¹`, `∂q̈/∂q = −M⁻¹ ∂τ/∂q` and
/// `∂q̈/∂q̇ = −M⁻¹ ∂τ/∂q̇`, checked (`inputs` names the arguments in the error).
#[inline(always)]
fn minus_minv_products(model: &Model, data: &mut Data, inputs: &'static str) -> Result<()> {
    invert_mass_matrix(model, data)?;
    let dv = &mut data.deriv;
    let n = model.dof();
    minus_minv_times(n, &dv.minv, &dv.dtau_dq, &mut dv.dqdd_dq);
    minus_minv_times(n, &dv.minv, &dv.dtau_dv, &mut dv.dqdd_dv);
    check_result("aba_derivatives", inputs, dv.dqdd_dq.as_slice())?;
    check_result("aba_derivatives", inputs, dv.dqdd_dv.as_slice())?;
    check_result("aba_derivatives", inputs, dv.minv.as_slice())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::test_chains::{presets_and_random_chains, wet_payload, with_friction};
    use crate::model::{presets, Medium};
    use crate::random::Rng;

    /// The three environments every check runs in: air with friction and armature, fresh water with
    /// a buoyant payload, sea water with a current (and friction).
    fn environments(model: &Model) -> Vec<Model> {
        let n = model.dof();
        let air = with_friction(model, 1.3, 0.7, 0.05).with_armature(vec![0.01; n]).unwrap();
        let fresh = model.clone().with_medium(Medium::fresh_water()).unwrap().with_payload(Some(wet_payload())).unwrap();
        let sea = with_friction(model, 1.3, 0.7, 0.05)
            .with_medium(Medium { current: Vector3::new(0.3, -0.2, 0.05), ..Medium::sea_water() })
            .unwrap();
        vec![air, fresh, sea]
    }

    /// What five-point central differences with h = 1e-4 allow (truncation `O(h⁴)`, rounding
    /// `ε |τ| / h`, relative to the entries and the floor of [`worst`]).
    const TOLERANCE: f64 = 1e-6;

    /// The same for ABA, whose own rounding limits its differences (see [`agreement`]).
    const TOLERANCE_ABA: f64 = 1e-5;

    /// The worst entry of `|analytic − fd| / (|analytic| + floor)` with `floor` 1e-3 of the matrix's
    /// largest entry: the entries' relative agreement, with entries a thousand times below the
    /// largest judged against a thousandth of it.
    fn worst(analytic: &DMatrix<f64>, fd: &DMatrix<f64>) -> f64 {
        let floor = 1e-3 * analytic.amax().max(1e-9);
        analytic.iter().zip(fd.iter()).map(|(a, f)| (a - f).abs() / (a.abs() + floor)).fold(0.0, f64::max)
    }

    /// Five-point central differences of `f` (a function of the state `x` into `dof` values) by the
    /// coordinates `offset..offset + dof` of `x`, step `h` (`crate::math::five_point_jacobian`).
    fn central(n: usize, x: &[f64], offset: usize, h: f64, f: impl FnMut(&[f64]) -> nalgebra::DVector<f64>) -> DMatrix<f64> {
        crate::math::five_point_jacobian(x, offset..offset + n, h, f)
    }

    /// The worst agreement of `(∂/∂q, ∂/∂q̇)` with five-point differences of `f` by the positions and
    /// velocities of `x`, and the differences by `q`: at the first of `steps` first; where that misses
    /// `tolerance`, the best of the others, counted in `other_step`. Differences trade truncation
    /// against rounding, and two places move the balance: the drag `n |n|` has a jump in its second
    /// derivative where a Gauss point's normal velocity crosses zero (a state within a few steps of
    /// it: the error falls as h², measured 1e-4 → 3e-6, 1e-5 → 9e-9), and ABA's own rounding, which
    /// a light wrist behind heavy links amplifies (measured on a `bravo5_mk2` state in a current: the
    /// error grows as 1/h, 1e-2 → 1.2e-6, 1e-3 → 1.1e-5, 1e-4 → 3e-5, 1e-5 → 4e-4). A wrong
    /// derivative misses at every step.
    fn agreement(
        n: usize,
        x: &[f64],
        (dq, dv): (&DMatrix<f64>, &DMatrix<f64>),
        mut f: impl FnMut(&[f64]) -> nalgebra::DVector<f64>,
        steps: &[f64],
        tolerance: f64,
        other_step: &mut usize,
    ) -> (f64, DMatrix<f64>) {
        let mut at = |h: f64| {
            let fd_q = central(n, x, 0, h, &mut f);
            let fd_v = central(n, x, n, h, &mut f);
            (worst(dq, &fd_q).max(worst(dv, &fd_v)), fd_q)
        };
        let first = at(steps[0]);
        if first.0 < tolerance {
            return first;
        }
        *other_step += 1;
        steps[1..].iter().map(|&h| at(h)).fold(first, |best, next| if next.0 < best.0 { next } else { best })
    }

    /// Every model of the checks: the presets and random 1–8-joint chains (prismatic joints, general
    /// placements), each in the three environments.
    fn models(seed: u64) -> Vec<Model> {
        presets_and_random_chains(&mut Rng::new(seed)).iter().flat_map(environments).collect()
    }

    /// Random state: positions and accelerations in ±3, velocities in ±2 with |q̇| ≥ 0.3 (outside the
    /// smooth Coulomb term's knee, whose third derivative spoils central differences there).
    fn state(rng: &mut Rng, n: usize) -> Vec<f64> {
        let mut x = vec![0.0; 3 * n];
        rng.fill_uniform(&mut x, -3.0, 3.0);
        for v in &mut x[n..2 * n] {
            *v = (*v * 2.0 / 3.0).signum() * (0.3 + v.abs() * 1.7 / 3.0);
        }
        x
    }

    /// `∂τ/∂q` and `∂τ/∂q̇` against central differences of RNEA (five points, h = 1e-4, to [`TOLERANCE`]),
    /// 1,000 states per preset and environment and 200 per random chain; `M` against the mass matrix.
    /// Negative checks: the comparison rejects a matrix with one entry off by 1e-4 of the largest,
    /// and in water the differences of the same arm in air (every 13th wet state).
    #[test]
    fn rnea_derivatives_match_central_differences() {
        let mut rng = Rng::new(71);
        let (mut states, mut worst_seen, mut other_step, mut wet_told_apart) = (0, 0.0_f64, 0, 0);
        for model in models(71) {
            let n = model.dof();
            let mut data = Data::new(&model);
            let mut reference = Data::new(&model);
            let count = if model.name() == "random" { 200 } else { 1000 };
            for _ in 0..count {
                let x = state(&mut rng, n);
                let (q, v, a) = (&x[..n], &x[n..2 * n], &x[2 * n..]);
                let d = rnea_derivatives(&model, &mut data, q, v, a).unwrap();
                let (dq, dv, m) = (d.dtau_dq.clone(), d.dtau_dv.clone(), d.mass.clone());
                let mut rnea_of = |y: &[f64]| crate::dynamics::rnea(&model, &mut reference, &y[..n], &y[n..2 * n], a).unwrap().clone();
                let (e, fd_q) = agreement(n, &x[..2 * n], (&dq, &dv), &mut rnea_of, &[1e-4, 1e-3, 1e-5], TOLERANCE, &mut other_step);
                assert!(e < TOLERANCE, "{} {:?}: {e:e}\n{dq}{fd_q}\n{dv}", model.name(), model.environment().medium);
                worst_seen = worst_seen.max(e);
                let mass = crate::dynamics::mass_matrix(&model, &mut reference, q).unwrap();
                assert_eq!(&m, mass);
                // The nominal pass is RNEA.
                let tau = crate::dynamics::rnea(&model, &mut reference, q, v, a).unwrap();
                assert!((&data.dyn_.tau - tau).amax() <= 1e-12 * tau.amax().max(1.0));
                states += 1;
                if states % 997 == 0 && worst(&dq, &fd_q) < TOLERANCE {
                    // The comparison's own resolution: one entry off by 1e-4 of the largest fails.
                    let mut off = dq.clone();
                    off[(n - 1, 0)] += 1e-4 * dq.amax();
                    assert!(worst(&off, &fd_q) > TOLERANCE, "the negative check passed");
                }
                if model.dynamics().water && !model.dynamics().cylinders.is_empty() && states % 13 == 0 {
                    // A physical negative check: the same arm's differences in air are not the wet
                    // derivatives (the fluid's part is seen by the comparison).
                    let dry = model.clone().with_medium(Medium::air()).unwrap();
                    let mut dry_data = Data::new(&dry);
                    let mut dry_of = |y: &[f64]| crate::dynamics::rnea(&dry, &mut dry_data, &y[..n], &y[n..2 * n], a).unwrap().clone();
                    let dry_q = central(n, &x[..2 * n], 0, 1e-4, &mut dry_of);
                    let dry_v = central(n, &x[..2 * n], n, 1e-4, &mut dry_of);
                    assert!(
                        worst(&dq, &dry_q).max(worst(&dv, &dry_v)) > 1e3 * TOLERANCE,
                        "{}: the dry arm's differences matched",
                        model.name()
                    );
                    wet_told_apart += 1;
                }
            }
        }
        assert_eq!(states, presets::PRESET_NAMES.len() * 3 * 1000 + 8 * 3 * 200);
        assert!(other_step * 100 < states, "{other_step} of {states} states needed the smaller step");
        assert!(wet_told_apart > 1000, "{wet_told_apart}");
        eprintln!("rnea derivatives: {states} states, worst {worst_seen:e}, {other_step} at another step");
    }

    /// `∂τ/∂q̇` inside the smooth Coulomb term's knee (`v_s = 0.5` rad/s, `|q̇| < 0.4`, where
    /// `F_c (1 − tanh²) / v_s` is most of the friction's slope): against five-point differences on
    /// 300 states of every preset; negative check: the differences of a ten times narrower knee are
    /// not it.
    #[test]
    fn the_friction_knee_is_differentiated() {
        let mut rng = Rng::new(103);
        for name in presets::PRESET_NAMES {
            let base = presets::by_name(name).unwrap().unwrap();
            let n = base.dof();
            let knee = |v_s: f64| with_friction(&base, 2.0, 0.3, v_s);
            let (model, narrow) = (knee(0.5), knee(0.05));
            let (mut data, mut reference) = (Data::new(&model), Data::new(&model));
            for _ in 0..300 {
                let mut x = vec![0.0; 3 * n];
                rng.fill_uniform(&mut x, -3.0, 3.0);
                for v in &mut x[n..2 * n] {
                    *v *= 0.13;
                }
                let (q, v, a) = (&x[..n], &x[n..2 * n], &x[2 * n..]);
                let dv = rnea_derivatives(&model, &mut data, q, v, a).unwrap().dtau_dv.clone();
                let mut rnea_of = |y: &[f64]| crate::dynamics::rnea(&model, &mut reference, q, &y[..n], a).unwrap().clone();
                let fd = central(n, v, 0, 1e-4, &mut rnea_of);
                assert!(worst(&dv, &fd) < TOLERANCE, "{name}: {:e}", worst(&dv, &fd));
                let mut other_data = Data::new(&narrow);
                let mut narrow_of = |y: &[f64]| crate::dynamics::rnea(&narrow, &mut other_data, q, &y[..n], a).unwrap().clone();
                assert!(worst(&dv, &central(n, v, 0, 1e-4, &mut narrow_of)) > TOLERANCE, "{name}: the narrow knee matched");
            }
        }
    }

    /// `∂q̈/∂q`, `∂q̈/∂q̇` against central differences of ABA, `M⁻¹` against the inverse of the mass
    /// matrix and the differences of ABA by `τ`, `q̈` against ABA: 300 states per preset and
    /// environment, 100 per random chain. Negative check as for RNEA.
    #[test]
    fn aba_derivatives_match_central_differences() {
        let mut rng = Rng::new(73);
        let (mut states, mut other_step) = (0, 0);
        for model in models(73) {
            let n = model.dof();
            let (mut data, mut reference) = (Data::new(&model), Data::new(&model));
            let count = if model.name() == "random" { 100 } else { 300 };
            for _ in 0..count {
                let x = state(&mut rng, n);
                let (q, v) = (&x[..n], &x[n..2 * n]);
                let tau: Vec<f64> = x[2 * n..].iter().map(|t| 5.0 * t).collect();
                let d = aba_derivatives(&model, &mut data, q, v, &tau).unwrap();
                let (dq, dv, minv, qdd) = (d.dqdd_dq.clone(), d.dqdd_dv.clone(), d.minv.clone(), d.qdd.clone());
                assert_eq!(&qdd, crate::dynamics::aba(&model, &mut reference, q, v, &tau).unwrap());
                let mut aba_of = |y: &[f64]| crate::dynamics::aba(&model, &mut reference, &y[..n], &y[n..2 * n], &tau).unwrap().clone();
                let (e, _) = agreement(n, &x[..2 * n], (&dq, &dv), &mut aba_of, &[1e-3, 1e-2, 1e-4], TOLERANCE_ABA, &mut other_step);
                assert!(e < TOLERANCE_ABA, "{} {:?}: {e:e}\n{dq}\n{dv}", model.name(), model.environment().medium);
                let fd_v = central(n, &x[..2 * n], n, 1e-4, &mut aba_of);
                let mut by_tau = |t: &[f64]| crate::dynamics::aba(&model, &mut reference, q, v, &t[..n]).unwrap().clone();
                // ABA is linear in τ: a wide step has no truncation error and little rounding.
                let fd_tau = central(n, &tau, 0, 1.0, &mut by_tau);
                let e = worst(&minv, &fd_tau);
                assert!(e < TOLERANCE_ABA, "{}: M⁻¹ {e:e}\n{minv}{fd_tau}", model.name());
                let m = crate::dynamics::mass_matrix(&model, &mut reference, q).unwrap();
                let identity = m * &minv;
                assert!((identity - DMatrix::identity(n, n)).amax() < 1e-10 * m.amax() * minv.amax());
                states += 1;
                if states % 499 == 0 && worst(&dv, &fd_v) < TOLERANCE_ABA {
                    let mut off = dv.clone();
                    off[(0, n - 1)] -= 1e-3 * dv.amax();
                    assert!(worst(&off, &fd_v) > TOLERANCE_ABA, "the negative check passed");
                }
            }
        }
        assert_eq!(states, presets::PRESET_NAMES.len() * 3 * 300 + 8 * 3 * 100);
        assert!(other_step * 100 < states, "{other_step} of {states} states needed the smaller step");
    }

    /// Random external wrenches for `n` joints: forces in ±20 N, torques in ±3 N·m, each of the
    /// `n + 1` zero with probability 1/3 (so single wrenches, on the tool alone or on a link, occur).
    fn random_wrenches(rng: &mut Rng, n: usize) -> Vec<Vector6<f64>> {
        (0..=n)
            .map(|_| {
                if rng.uniform(0.0, 1.0) < 1.0 / 3.0 {
                    return Vector6::zeros();
                }
                let mut w = [0.0; 6];
                rng.fill_uniform(&mut w[..3], -20.0, 20.0);
                rng.fill_uniform(&mut w[3..], -3.0, 3.0);
                Vector6::from_column_slice(&w)
            })
            .collect()
    }

    /// `∂τ/∂q` and `∂τ/∂q̇` with external wrenches (held in world axes) against central differences
    /// of `rnea_with_wrenches` at the same wrenches: 200 states per preset and environment, 50 per
    /// random chain (prismatic joints, general placements); the torques against
    /// `rnea_with_wrenches`, `∂τ/∂q̇` and `M` against the derivatives without wrenches (a constant
    /// wrench adds nothing to them). Negative check: `∂τ/∂q` without the wrenches' term (the
    /// derivatives of `rnea` alone) misses the differences on every state where that term is over
    /// 1 % of the matrix (over 80 % of the states).
    #[test]
    fn rnea_derivatives_with_wrenches_match_central_differences() {
        let mut rng = Rng::new(89);
        let (mut states, mut other_step, mut dropped_misses, mut significant) = (0, 0, 0, 0);
        for model in models(89) {
            let n = model.dof();
            let (mut data, mut reference) = (Data::new(&model), Data::new(&model));
            let count = if model.name() == "random" { 50 } else { 200 };
            for _ in 0..count {
                let x = state(&mut rng, n);
                let fext = random_wrenches(&mut rng, n);
                let (q, v, a) = (&x[..n], &x[n..2 * n], &x[2 * n..]);
                let d = rnea_derivatives_with_wrenches(&model, &mut data, q, v, a, &fext).unwrap();
                let (dq, dv, m) = (d.dtau_dq.clone(), d.dtau_dv.clone(), d.mass.clone());
                let tau = data.dyn_.tau.clone();
                let expected = crate::dynamics::rnea_with_wrenches(&model, &mut reference, q, v, a, &fext).unwrap();
                assert!((&tau - expected).amax() <= 1e-12 * expected.amax().max(1.0), "{}: torques", model.name());
                let mut rnea_of = |y: &[f64]| {
                    crate::dynamics::rnea_with_wrenches(&model, &mut reference, &y[..n], &y[n..2 * n], a, &fext).unwrap().clone()
                };
                let (e, fd_q) = agreement(n, &x[..2 * n], (&dq, &dv), &mut rnea_of, &[1e-4, 1e-3, 1e-5], TOLERANCE, &mut other_step);
                assert!(e < TOLERANCE, "{} {:?}: {e:e}\n{dq}{fd_q}", model.name(), model.environment().medium);
                let plain = rnea_derivatives(&model, &mut reference, q, v, a).unwrap();
                assert_eq!(&dv, plain.dtau_dv);
                assert_eq!(&m, plain.mass);
                // Where the wrenches' term is more than 1 % of the matrix (a wrench on the first
                // body at a point on its axis has none), the comparison must see it dropped.
                if (&dq - plain.dtau_dq).amax() > 1e-2 * dq.amax() {
                    significant += 1;
                    dropped_misses += usize::from(worst(plain.dtau_dq, &fd_q) > 1e3 * TOLERANCE);
                }
                states += 1;
            }
        }
        assert_eq!(states, presets::PRESET_NAMES.len() * 3 * 200 + 8 * 3 * 50);
        assert!(other_step * 100 < states, "{other_step} of {states} states needed another step");
        assert_eq!(dropped_misses, significant, "the derivative without the wrenches' term matched the differences");
        assert!(significant * 10 > states * 8, "{significant} of {states}");
        eprintln!("rnea derivatives with wrenches: {states} states, {significant} with a term over 1 %, {other_step} at another step");
    }

    /// The wrenches' term alone, one wrench at a time (each link's, the tool's; force only, torque
    /// only) on every preset in air: the difference of the derivatives with and without it against
    /// central differences of `−Jᵀ w` built from the tool Jacobian or the link frame's Jacobian
    /// (`crate::jacobian`, not the dynamics), 20 states each. Negative check: the same term of
    /// Pinocchio's convention (the wrench turning with its body, `∂w/∂q_k = ω_k × w` for the joints
    /// before it) is not it on any state.
    #[test]
    fn the_wrench_term_is_the_derivative_of_minus_jacobian_transpose_w() {
        // The geometric Jacobian (world axes) of the point of wrench k, from forward kinematics:
        // columns of the joints before its body `[z × (p − o); z]` or `[z; 0]`, zeros after.
        fn point_jacobian(model: &Model, data: &mut Data, q: &[f64], k: usize) -> DMatrix<f64> {
            let n = model.dof();
            crate::kinematics::forward_kinematics(model, data, q).unwrap();
            let frame = if k < n { crate::model::Frame::Link(k) } else { crate::model::Frame::Tool };
            let p = data.frame_pose(model, frame).translation.vector;
            let mut j = DMatrix::zeros(6, n);
            for l in 0..=k.min(n - 1) {
                let f = data.joint_frame(l);
                let z: Vector3<f64> = f.rotation.matrix().column(2).into_owned();
                let column = match model.joints()[l].kind {
                    JointKind::Revolute => six(&z.cross(&(p - f.translation.vector)), &z),
                    JointKind::Prismatic => six(&z, &Vector3::zeros()),
                };
                j.column_mut(l).copy_from(&column);
            }
            j
        }
        let mut rng = Rng::new(97);
        let mut checked = 0;
        for name in presets::PRESET_NAMES {
            let model = presets::by_name(name).unwrap().unwrap();
            let n = model.dof();
            let (mut data, mut reference) = (Data::new(&model), Data::new(&model));
            for k in 0..=n {
                for part in [0..3, 3..6] {
                    for _ in 0..20 {
                        let x = state(&mut rng, n);
                        let (q, v, a) = (&x[..n], &x[n..2 * n], &x[2 * n..]);
                        let mut fext = vec![Vector6::zeros(); n + 1];
                        for r in part.clone() {
                            fext[k][r] = rng.uniform(-10.0, 10.0);
                        }
                        let with = rnea_derivatives_with_wrenches(&model, &mut data, q, v, a, &fext).unwrap().dtau_dq.clone();
                        let term = with - rnea_derivatives(&model, &mut data, q, v, a).unwrap().dtau_dq;
                        let mut minus_jt_w = |y: &[f64]| -(point_jacobian(&model, &mut reference, y, k).transpose() * fext[k]);
                        let fd = central(n, q, 0, 1e-4, &mut minus_jt_w);
                        assert!((&term - &fd).amax() <= 1e-8 * fd.amax().max(1.0), "{name} wrench {k}: {term}{fd}");
                        // Pinocchio's local-frame wrench: the extra −Jᵀ (ω_l × w) in column l ≤ body.
                        let j = point_jacobian(&model, &mut reference, q, k);
                        let body = k.min(n - 1);
                        let mut local = term.clone();
                        for l in 0..=body {
                            let w_l = Vector3::new(j[(3, l)], j[(4, l)], j[(5, l)]);
                            let (f, m) = (fext[k].fixed_rows::<3>(0).into_owned(), fext[k].fixed_rows::<3>(3).into_owned());
                            let turned = six(&w_l.cross(&f), &w_l.cross(&m));
                            local.column_mut(l).axpy(-1.0, &(j.transpose() * turned), 1.0);
                        }
                        // A revolute joint before the body turns the wrench and makes the two differ
                        // (the body's own joint may not: a wrench on its axis turns without a moment).
                        if (0..body).any(|l| model.joints()[l].kind == JointKind::Revolute) {
                            assert!((&local - &fd).amax() > 1e-4 * fd.amax().max(1e-3), "{name} wrench {k}: the local-frame term matched");
                        }
                        checked += 1;
                    }
                }
            }
        }
        let joints: usize = presets::PRESET_NAMES.iter().map(|name| presets::by_name(name).unwrap().unwrap().dof() + 1).sum();
        assert_eq!(checked, joints * 2 * 20);
    }

    /// `∂q̈/∂q`, `∂q̈/∂q̇` with external wrenches against central differences of `aba_with_wrenches`
    /// at the same wrenches, `q̈` against it, `M⁻¹` against the derivatives without wrenches: 100
    /// states per preset and environment, 30 per random chain. Negative check: `−M⁻¹ ∂τ/∂q` with the
    /// wrenches' term dropped misses the differences wherever that term is over 1 % (over 80 % of
    /// the states).
    #[test]
    fn aba_derivatives_with_wrenches_match_central_differences() {
        let mut rng = Rng::new(101);
        let (mut states, mut other_step, mut dropped_misses, mut significant) = (0, 0, 0, 0);
        for model in models(101) {
            let n = model.dof();
            let (mut data, mut reference) = (Data::new(&model), Data::new(&model));
            let count = if model.name() == "random" { 30 } else { 100 };
            for _ in 0..count {
                let x = state(&mut rng, n);
                let fext = random_wrenches(&mut rng, n);
                let (q, v) = (&x[..n], &x[n..2 * n]);
                let tau: Vec<f64> = x[2 * n..].iter().map(|t| 5.0 * t).collect();
                let d = aba_derivatives_with_wrenches(&model, &mut data, q, v, &tau, &fext).unwrap();
                let (dq, dv, minv, qdd) = (d.dqdd_dq.clone(), d.dqdd_dv.clone(), d.minv.clone(), d.qdd.clone());
                assert_eq!(&qdd, crate::dynamics::aba_with_wrenches(&model, &mut reference, q, v, &tau, &fext).unwrap());
                let mut aba_of = |y: &[f64]| {
                    crate::dynamics::aba_with_wrenches(&model, &mut reference, &y[..n], &y[n..2 * n], &tau, &fext).unwrap().clone()
                };
                let (e, fd_q) = agreement(n, &x[..2 * n], (&dq, &dv), &mut aba_of, &[1e-3, 1e-2, 1e-4], TOLERANCE_ABA, &mut other_step);
                assert!(e < TOLERANCE_ABA, "{} {:?}: {e:e}\n{dq}{fd_q}", model.name(), model.environment().medium);
                assert_eq!(&minv, crate::dynamics::minverse(&model, &mut reference, q).unwrap());
                let plain = rnea_derivatives(&model, &mut reference, q, v, qdd.as_slice()).unwrap().dtau_dq.clone();
                let dropped = -(&minv * plain);
                if (&dq - &dropped).amax() > 1e-2 * dq.amax() {
                    significant += 1;
                    dropped_misses += usize::from(worst(&dropped, &fd_q) > 1e2 * TOLERANCE_ABA);
                }
                states += 1;
            }
        }
        assert_eq!(states, presets::PRESET_NAMES.len() * 3 * 100 + 8 * 3 * 30);
        assert!(other_step * 100 < states, "{other_step} of {states} states needed another step");
        assert_eq!(dropped_misses, significant, "the derivative without the wrenches' term matched the differences");
        assert!(significant * 10 > states * 8, "{significant} of {states}");
    }

    /// Bad wrenches are refused by name, as by `rnea_with_wrenches`: a wrong count, a NaN entry
    /// (index `6 k + r` in the flattened wrenches).
    #[test]
    fn bad_wrenches_are_refused() {
        let model = presets::bravo7().unwrap();
        let n = model.dof();
        let mut data = Data::new(&model);
        let z = vec![0.0; n];
        let short = vec![Vector6::zeros(); n];
        let err = rnea_derivatives_with_wrenches(&model, &mut data, &z, &z, &z, &short).unwrap_err();
        assert!(
            matches!(err, crate::Error::SizeMismatch { what: "f_ext (dof + 1 wrenches)", expected, got } if expected == n + 1 && got == n),
            "{err}"
        );
        let mut nan = vec![Vector6::zeros(); n + 1];
        nan[2][4] = f64::NAN;
        let err = aba_derivatives_with_wrenches(&model, &mut data, &z, &z, &z, &nan).unwrap_err();
        assert!(matches!(err, crate::Error::NonFinite { what: "f_ext", index: 16, .. }), "{err}");
        let err = rnea_derivatives_with_wrenches(&model, &mut data, &z, &z, &z, &nan).unwrap_err();
        assert!(matches!(err, crate::Error::NonFinite { what: "f_ext", index: 16, .. }), "{err}");
    }

    /// `∂g/∂q` against central differences of the holding torque, and symmetric (a potential's
    /// Hessian); in a current too (the holding torque is of still water). 300 states per model.
    /// Negative check: the derivative of RNEA at rest in the current (which holds the current's
    /// drag) is not it.
    #[test]
    fn gravity_derivatives_match_central_differences() {
        let mut rng = Rng::new(79);
        let mut drag_differs = 0;
        for model in models(79) {
            let n = model.dof();
            let (mut data, mut reference) = (Data::new(&model), Data::new(&model));
            for _ in 0..300 {
                let q: Vec<f64> = (0..n).map(|_| rng.uniform(-3.0, 3.0)).collect();
                let dg = gravity_derivatives(&model, &mut data, &q).unwrap().clone();
                let mut g_of = |y: &[f64]| crate::dynamics::gravity_torque(&model, &mut reference, y).unwrap().clone();
                let fd = central(n, &q, 0, 1e-4, &mut g_of);
                let e = worst(&dg, &fd);
                assert!(e < TOLERANCE, "{}: {e:e}\n{dg}{fd}", model.name());
                assert!((&dg - dg.transpose()).amax() <= 1e-10 * dg.amax().max(1e-9), "{}: not symmetric\n{dg}", model.name());
                if model.dynamics().flowing {
                    let zeros = vec![0.0; n];
                    let at_rest = rnea_derivatives(&model, &mut data, &q, &zeros, &zeros).unwrap();
                    drag_differs += usize::from(worst(at_rest.dtau_dq, &fd) > TOLERANCE);
                }
            }
        }
        assert!(drag_differs > 300 * presets::PRESET_NAMES.len(), "{drag_differs}");
    }

    /// `∂(M w)/∂q` against central differences of `M(q) w`.
    #[test]
    fn mass_times_derivative_matches_central_differences() {
        let mut rng = Rng::new(83);
        for model in models(83) {
            let n = model.dof();
            let (mut data, mut reference) = (Data::new(&model), Data::new(&model));
            for _ in 0..100 {
                let x = state(&mut rng, n);
                let (q, w) = (&x[..n], &x[2 * n..]);
                mass_times_derivative(&model, &mut data, q, w).unwrap();
                let analytic = data.deriv.dtau_dq.clone();
                let wv = nalgebra::DVector::from_column_slice(w);
                let mut mw = |y: &[f64]| crate::dynamics::mass_matrix(&model, &mut reference, y).unwrap() * &wv;
                let fd = central(n, q, 0, 1e-4, &mut mw);
                let e = worst(&analytic, &fd);
                assert!(e < TOLERANCE, "{}: {e:e}\n{analytic}{fd}", model.name());
            }
        }
    }
}
