//! The water's forces on each body: buoyancy, drag and added mass of its hydrodynamic cylinders
//! (the model is documented in [`crate::model::body`]), in world coordinates or (RNEA) in the joints' frames. All vanish in air.

use nalgebra::{IsometryMatrix3, Vector3, Vector6};
#[cfg(test)]
use nalgebra::{Matrix3, Matrix6};

use crate::data::{CylinderLanes, Data, DynamicsData};
use crate::model::derived::{Cylinder, CylinderGroup, LANES};
use crate::model::Model;
use crate::spatial::{cross_force, force_at, point_velocity};

/// A cylinder's centre and unit axis in world coordinates.
#[inline(always)]
fn world_cylinder(frame: &IsometryMatrix3<f64>, c: &Cylinder) -> (Vector3<f64>, Vector3<f64>) {
    ((frame * nalgebra::Point3::from(c.center)).coords, frame.rotation * c.axis)
}

/// `y ↦ k (y − u (u·y))`: an inertia `k` acting normal to the axis `u`.
#[inline(always)]
fn normal_part(k: f64, u: &Vector3<f64>, y: &Vector3<f64>) -> Vector3<f64> {
    (y - u * u.dot(y)) * k
}

/// `M_A x` for a cylinder's added mass (centre `c`, axis `u`, world) and a spatial motion `x` about
/// the origin: `[A v_c; C ω + c × A v_c]` with `v_c = x_O + ω × c`.
#[inline(always)]
fn added_mul(cyl: &Cylinder, c: &Vector3<f64>, u: &Vector3<f64>, x: &Vector6<f64>) -> Vector6<f64> {
    let w: Vector3<f64> = x.fixed_rows::<3>(3).into_owned();
    let lin = normal_part(cyl.added_mass, u, &point_velocity(x, c));
    let ang = normal_part(cyl.added_inertia, u, &w) + c.cross(&lin);
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}

/// The 6 × 6 added-mass matrix of a cylinder about the world origin.
#[cfg(test)]
fn added_matrix(cyl: &Cylinder, c: &Vector3<f64>, u: &Vector3<f64>) -> Matrix6<f64> {
    let n = Matrix3::identity() - u * u.transpose();
    let a = n * cyl.added_mass;
    let cx = crate::spatial::skew(c);
    let cxa = cx * a;
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-(a * cx)));
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&cxa);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&(n * cyl.added_inertia - cxa * cx));
    m
}

/// Adds to each body's force `data.dyn_.f[i]` the fluid's demand on it (nothing in air) beyond what
/// its inertia with the cylinders' rods already answers, for the body velocities and the
/// accelerations the added mass responds to given to [`record_motion`]: the true acceleration
/// `acc − a_g` in RNEA, or `−a_g` in ABA (whose articulated inertias hold the added mass `M_A`
/// itself, see [`total_inertia`]). After `setup(.., BodyInertia::WithRods)`, `I_T acc + v ×* I_T v`
/// plus this is the body's whole demand, `I_R acc + v ×* I_R v + M_A x + v_r ×* M_A v_r` minus
/// buoyancy and drag (`I_T = I_R + Σ rods`; the added mass acts on the velocity `v_r` relative to
/// the current) — in RNEA; ABA's articulated inertias start from `I_T − Σ m_a ℓ ℓᵀ = I_R + M_A`
/// instead of `I_T` for `acc`, which the lines' term with `x = −a_g` accounts for.
///
/// What is left, per body and per cylinder (`M_A = rod − m_a ℓ ℓᵀ`, `ℓ = [u; c × u]`):
/// - the rods answer `a_g` too (`I_rod acc = I_rod x + I_rod a_g`): `−I_rod a_g = [m g; h × g]`, the
///   same form as buoyancy, so the two are one force of the lift mass and moment;
/// - in a current the rods' velocity product used `v`, not `v_r`: with `w = ω × v_f` the difference
///   `v_r ×* I_rod v_r − v ×* I_rod v` is `−[m w; h × w]` (it needs only the rods' mass `m` and
///   first moment `h`);
/// - each line: `−m_a (ℓ (ℓ·x) + v_r ×* ℓ (ℓ·v_r))`, with `ℓ·y` the axial component of `y` at the
///   centre `c`; it is a force `−m_a (u k + α ω × u)` at `c` (`k = u·x_c`, `α = u·v_c`) and a couple
///   `−m_a α v_c × u`;
/// - the drag: normal at the two Gauss points `c ± s u`, whose normal velocities are `v_n ± s ω × u`
///   (their axial velocity is the centre's, `u · (ω × u) = 0`), so the end-face drag is one force at
///   `c`, with no square root (`|v_a| = |α|`); the two normal forces are their sum at `c` and a
///   couple `s u × (d₊ − d₋)`.
///
/// The cylinders are computed [`LANES`] at a time (`DynamicsCache::cylinder_groups`), after the
/// algorithm's forward pass: one cylinder is a long chain of dependent operations; side by side,
/// coordinate by coordinate, the compiler turns them into SIMD instructions and the chains overlap.
/// Their inputs are laid out that way where they are computed ([`place_cylinders`] in the setup,
/// [`record_motion`] in the forward pass), so this reads whole lanes.
pub(crate) fn add_fluid_forces(model: &Model, data: &mut Data) {
    let dyn_ = model.dynamics();
    if !dyn_.water {
        return;
    }
    let dd = &mut data.dyn_;
    for (i, jd) in dyn_.joints.iter().enumerate() {
        let w = dd.v[i].fixed_rows::<3>(3).into_owned();
        dd.f[i] += lift_force(model, jd, &dyn_.gravity, &dd.lift_moment[i], &dyn_.current, &dd.rod_moment[i], &w);
    }
    add_cylinder_forces(model, dd, CylinderGeometry::World);
}

/// Body `i`'s buoyancy with its rods' `−I_rod a_g` (the lift) and, in a current, its rods'
/// velocity-product correction (see [`add_fluid_forces`]), in any one frame: gravity `g`, the lift's
/// first moment `lift_moment`, the current `current`, the rods' first moment `rod_moment` and the
/// body's angular velocity `w` all in that frame's axes, moments about its origin.
#[inline(always)]
pub(crate) fn lift_force(
    model: &Model,
    jd: &crate::model::derived::JointDynamics,
    g: &Vector3<f64>,
    lift_moment: &Vector3<f64>,
    current: &Vector3<f64>,
    rod_moment: &Vector3<f64>,
    w: &Vector3<f64>,
) -> Vector6<f64> {
    // Buoyancy −ρV g at the centre of buoyancy (the body needs that much less) and −I_rod a_g.
    let mut force = g * jd.lift_mass;
    let mut moment = lift_moment.cross(g);
    if model.dynamics().flowing {
        let wc = w.cross(current);
        force -= wc * jd.rod_mass;
        moment -= rod_moment.cross(&wc);
    }
    Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z)
}

/// Where [`add_cylinder_forces`] finds the cylinders' geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum CylinderGeometry {
    /// World coordinates, placed in the lanes by the setup ([`place_cylinders`]).
    World,
    /// The joints' frames: the model's own, constant (`CylinderGroup::center`, `axis`).
    JointFrames,
}

/// The lines' added mass and the drag of every cylinder (see [`add_fluid_forces`]), on the geometry
/// `geometry` and the motion in their lanes (in the same frames), added to their bodies' forces `dd.f`.
#[inline]
pub(crate) fn add_cylinder_forces(model: &Model, dd: &mut DynamicsData, geometry: CylinderGeometry) {
    for (group, lanes) in model.dynamics().cylinder_groups.iter().zip(&dd.cylinder_lanes) {
        // Unused lanes hold zeros or an earlier model's values; their coefficients are zero and
        // they are never read back.
        let (c, u) = match geometry {
            CylinderGeometry::World => (&lanes.c, &lanes.u),
            CylinderGeometry::JointFrames => (&group.center, &group.axis),
        };
        let forces = cylinder_forces(group, c, u, lanes);
        for l in 0..group.count {
            dd.f[group.joint[l]] += Vector6::from_fn(|k, _| forces[k][l]);
        }
    }
}

/// The cylinders' world centres and axes into their lanes, from their joints' frames (the
/// dynamics' setup, in a fluid).
#[inline]
pub(crate) fn place_cylinders(model: &Model, data: &mut Data) {
    for (k, cyl) in model.dynamics().cylinders.iter().enumerate() {
        let (c, u) = world_cylinder(&data.joint_frames[cyl.joint], cyl);
        let (group, l) = lane_of(k);
        let lanes = &mut data.dyn_.cylinder_lanes[group];
        for e in 0..3 {
            (lanes.c[e][l], lanes.u[e][l]) = (c[e], u[e]);
        }
    }
}

/// Cylinder `k`'s group and lane (groups are consecutive runs of [`LANES`] cylinders).
#[inline(always)]
fn lane_of(k: usize) -> (usize, usize) {
    (k / LANES, k % LANES)
}

/// Body `i`'s velocity `v` and the acceleration its added mass responds to, `x`, for
/// [`add_fluid_forces`]: into `dd.v` and its cylinders' lanes (the velocity there relative to the
/// current `current`). All in the frame of the lanes' geometry (world, or the joint's frame), about
/// its origin. In the forward pass, where they are computed.
#[inline]
pub(crate) fn record_motion(model: &Model, dd: &mut DynamicsData, i: usize, v: &Vector6<f64>, x: &Vector6<f64>, current: &Vector3<f64>) {
    let dyn_ = model.dynamics();
    dd.v[i] = *v;
    let (start, end) = dyn_.cylinder_ranges[i];
    for k in start..end {
        let (group, l) = lane_of(k);
        let lanes = &mut dd.cylinder_lanes[group];
        for e in 0..3 {
            lanes.v[e][l] = v[e] - current[e];
            lanes.v[e + 3][l] = v[e + 3];
            lanes.x[e][l] = x[e];
            lanes.x[e + 3][l] = x[e + 3];
        }
    }
}

/// The lines' added mass and the drag of a group of cylinders (see [`add_fluid_forces`]): each
/// cylinder's force and its moment about the world origin, `[coordinate][lane]`. One loop over the
/// lanes of straight-line scalar code, which the compiler vectorises across them.
#[inline(always)]
fn cylinder_forces(
    group: &CylinderGroup,
    centers: &[[f64; LANES]; 3],
    axes: &[[f64; LANES]; 3],
    lanes: &CylinderLanes,
) -> [[f64; LANES]; 6] {
    let mut out = [[0.0; LANES]; 6];
    for l in 0..LANES {
        let three = |a: &[[f64; LANES]], o: usize| Vector3::new(a[o][l], a[o + 1][l], a[o + 2][l]);
        let (c, u) = (three(centers, 0), three(axes, 0));
        let (vl, w, xl, xw) = (three(&lanes.v, 0), three(&lanes.v, 3), three(&lanes.x, 0), three(&lanes.x, 3));
        // The relative velocity at the centre, along the axis (α) and normal to it.
        let vc = vl + w.cross(&c);
        let along = u.dot(&vc);
        let vn = vc - u * along;
        let k = u.dot(&(xl + xw.cross(&c)));
        let wu = w.cross(&u);
        let s = group.gauss_offset[l];
        let (n_plus, n_minus) = (vn + wu * s, vn - wu * s);
        let (linear, quadratic) = (group.linear[l], group.quadratic_normal[l]);
        let d_plus = n_plus * (linear + quadratic * n_plus.norm());
        let d_minus = n_minus * (linear + quadratic * n_minus.norm());
        let m_a = group.added_mass[l];
        let m_along = m_a * along;
        let at_c = d_plus + d_minus + u * (group.quadratic_axial_both[l] * along * along.abs() - m_a * k) - wu * m_along;
        let moment = c.cross(&at_c) + u.cross(&((d_plus - d_minus) * s + vn * m_along));
        for e in 0..3 {
            out[e][l] = at_c[e];
            out[e + 3][l] = moment[e];
        }
    }
    out
}

/// The fluid's whole demand on body `i` on its rigid setup, point by point as documented (added mass
/// as two 6-vector products of the full 6 × 6, drag at each Gauss point): the reference
/// [`add_fluid_forces`] is tested against.
#[cfg(test)]
pub(crate) fn fluid_force_reference(model: &Model, data: &Data, i: usize, v: &Vector6<f64>, x: &Vector6<f64>) -> Vector6<f64> {
    let dyn_ = model.dynamics();
    if !dyn_.water {
        return Vector6::zeros();
    }
    let current = dyn_.current;
    let vr = v - Vector6::new(current.x, current.y, current.z, 0.0, 0.0, 0.0);
    let g = &dyn_.gravity;
    let bm = dyn_.joints[i].buoyancy_mass;
    let moment = data.dyn_.buoyancy_moment[i].cross(g);
    let mut f = Vector6::new(g.x * bm, g.y * bm, g.z * bm, moment.x, moment.y, moment.z);
    let frame = &data.joint_frames[i];
    let (start, end) = dyn_.cylinder_ranges[i];
    for cyl in &dyn_.cylinders[start..end] {
        let (c, u) = world_cylinder(frame, cyl);
        f += added_mul(cyl, &c, &u, x) + cross_force(&vr, &added_mul(cyl, &c, &u, &vr));
        for s in [-cyl.gauss_offset, cyl.gauss_offset] {
            let point = c + u * s;
            let vp = point_velocity(&vr, &point);
            let va = u * vp.dot(&u);
            let vn = vp - va;
            let drag = -(vn * (cyl.linear + cyl.quadratic_normal * vn.norm()) + va * (cyl.quadratic_axial * va.norm()));
            f -= force_at(&point, &drag);
        }
    }
    f
}

/// Added mass of body `i` (its cylinders) times `x`, world.
#[inline]
pub(crate) fn added_times(model: &Model, data: &Data, i: usize, x: &Vector6<f64>) -> Vector6<f64> {
    let dyn_ = model.dynamics();
    let (start, end) = dyn_.cylinder_ranges[i];
    let frame = &data.joint_frames[i];
    dyn_.cylinders[start..end].iter().fold(Vector6::zeros(), |acc, cyl| {
        let (c, u) = world_cylinder(frame, cyl);
        acc + added_mul(cyl, &c, &u, x)
    })
}

/// The added mass of body `i` (its cylinders) in world coordinates, 6 × 6, entry by entry: the
/// reference for [`total_inertia`].
#[cfg(test)]
pub(crate) fn added_inertia(model: &Model, data: &Data, i: usize) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    let dyn_ = model.dynamics();
    let (start, end) = dyn_.cylinder_ranges[i];
    let frame = &data.joint_frames[i];
    for cyl in &dyn_.cylinders[start..end] {
        let (c, u) = world_cylinder(frame, cyl);
        m += added_matrix(cyl, &c, &u);
    }
    m
}

/// The total (rigid + added) inertia of body `i` in world coordinates, 6 × 6, into `dd.ia[i]`, after
/// `setup(.., BodyInertia::WithRods)` (which places the cylinders in their lanes): its
/// inertia with the rods, minus `m_a ℓ ℓᵀ` on each cylinder's line `ℓ = [u; c × u]` (the split of
/// `model::derived::JointDynamics::inertial_mass`): fewer operations than the full 6 × 6 of each
/// cylinder. Written in place: a 6 × 6 returned by value was copied by `memmove` where the
/// function was not inlined (the Python module's ABA: 889 → 774 ns a state in a batch).
#[inline(always)]
pub(crate) fn total_inertia(model: &Model, dd: &mut DynamicsData, i: usize) {
    let dyn_ = model.dynamics();
    let (start, end) = dyn_.cylinder_ranges[i];
    let mut total = dd.inertia[i].matrix();
    for (k, cyl) in (start..end).zip(&dyn_.cylinders[start..end]) {
        let (group, l) = lane_of(k);
        let lanes = &dd.cylinder_lanes[group];
        let (c, u) = (Vector3::from_fn(|e, _| lanes.c[e][l]), Vector3::from_fn(|e, _| lanes.u[e][l]));
        let m = c.cross(&u);
        let line = Vector6::new(u.x, u.y, u.z, m.x, m.y, m.z);
        total.ger(-cyl.added_mass, &line, &line, 1.0);
    }
    dd.ia[i] = total;
}

/// The fluid's demand on body `i` per unit of each cylinder coefficient, world, about the origin:
/// calls `column(hydro_slot, [C_D, C_ax, c_lin, C_a])` once per cylinder of the body. `v` is the
/// body's velocity, `x` the acceleration the added mass responds to (`a − a_g`), as in the
/// point-by-point form of the fluid's demand (`fluid_force_reference`, the tests' reference), whose
/// drag and added-mass terms are these columns times the coefficients.
#[inline]
pub(crate) fn cylinder_columns(
    model: &Model,
    data: &Data,
    i: usize,
    v: &Vector6<f64>,
    x: &Vector6<f64>,
    mut column: impl FnMut(usize, [Vector6<f64>; 4]),
) {
    let dyn_ = model.dynamics();
    let current = dyn_.current;
    let vr = v - Vector6::new(current.x, current.y, current.z, 0.0, 0.0, 0.0);
    let frame = &data.joint_frames[i];
    let (start, end) = dyn_.cylinder_ranges[i];
    for cyl in &dyn_.cylinders[start..end] {
        let (c, u) = world_cylinder(frame, cyl);
        let units = &cyl.per_unit;
        let unit = Cylinder { added_mass: units.added_mass, added_inertia: units.added_inertia, ..*cyl };
        let added = added_mul(&unit, &c, &u, x) + cross_force(&vr, &added_mul(&unit, &c, &u, &vr));
        let (mut normal, mut axial, mut linear) = (Vector6::zeros(), Vector6::zeros(), Vector6::zeros());
        for s in [-cyl.gauss_offset, cyl.gauss_offset] {
            let point = c + u * s;
            let vp = point_velocity(&vr, &point);
            let va = u * vp.dot(&u);
            let vn = vp - va;
            normal += force_at(&point, &(vn * (units.quadratic_normal * vn.norm())));
            axial += force_at(&point, &(va * (units.quadratic_axial * va.norm())));
            linear += force_at(&point, &(vn * units.linear));
        }
        column(cyl.hydro_slot, [normal, axial, linear, added]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::Data;
    use crate::model::presets;
    use crate::model::Medium;
    use crate::random::Rng;
    use crate::spatial::RigidInertia;

    /// The identity the mass matrix rests on: a cylinder's added mass about the origin is a thin rod
    /// (mass `m_a` at `c`, `I_c = I_a (E − uuᵀ)`) minus `m_a ℓ ℓᵀ`, `ℓ = [u; c × u]`.
    #[test]
    fn added_mass_is_a_rod_minus_a_rank_one_line() {
        let model = presets::bravo7().unwrap().with_medium(Medium::fresh_water()).unwrap();
        let cyl = model.dynamics().cylinders[2];
        let mut rng = Rng::new(7);
        for _ in 0..1000 {
            let c = Vector3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
            let u = Vector3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)).normalize();
            let full = added_matrix(&cyl, &c, &u);
            let rod = RigidInertia::from_com(cyl.added_mass, &c, &((Matrix3::identity() - u * u.transpose()) * cyl.added_inertia));
            let m = c.cross(&u);
            let line = Vector6::new(u.x, u.y, u.z, m.x, m.y, m.z);
            let split = rod.matrix() - line * line.transpose() * cyl.added_mass;
            assert!(full.amax() > 1e-3);
            assert!((full - split).amax() <= 1e-14 * full.amax(), "{}", (full - split).amax());
        }
    }

    /// A body's whole demand as RNEA computes it (inertia with the rods from
    /// `setup(.., WithRods)`, plus [`add_fluid_forces`]) against the rigid body plus the point-by-point
    /// reference with the full added mass; the total inertia against rigid plus the full 6 × 6
    /// added mass. Per body, on seeded states of every preset in fresh water (payload) and in sea
    /// water with a current.
    #[test]
    fn fluid_force_and_total_inertia_match_their_references() {
        use crate::dynamics::world::{gravity_acceleration, setup, BodyInertia};
        let mut rng = Rng::new(29);
        let payload = crate::model::Payload::point_mass(0.5, Vector3::new(0.02, 0.0, 0.03));
        let mut checked = 0;
        for name in presets::PRESET_NAMES {
            let model = presets::by_name(name).unwrap().unwrap();
            let wet = model.with_medium(Medium::fresh_water()).unwrap().with_payload(Some(payload)).unwrap();
            let current = wet.clone().with_medium(Medium { current: Vector3::new(0.3, -0.2, 0.05), ..Medium::sea_water() }).unwrap();
            for model in [wet, current] {
                let (mut rigid, mut with_rods) = (Data::new(&model), Data::new(&model));
                let n = model.dof();
                let a_g = gravity_acceleration(&model);
                for _ in 0..1000 {
                    let q: Vec<f64> = (0..n).map(|_| rng.uniform(-3.0, 3.0)).collect();
                    setup(&model, &mut rigid, &q, BodyInertia::Rigid).unwrap();
                    setup(&model, &mut with_rods, &q, BodyInertia::WithRods).unwrap();
                    let mut six = || Vector6::from_fn(|_, _| rng.uniform(-3.0, 3.0));
                    let motion: Vec<(Vector6<f64>, Vector6<f64>)> = (0..n).map(|_| (six(), six())).collect();
                    for (i, (v, x)) in motion.iter().enumerate() {
                        record_motion(&model, &mut with_rods.dyn_, i, v, x, &model.dynamics().current);
                        with_rods.dyn_.f[i] = Vector6::zeros();
                    }
                    add_fluid_forces(&model, &mut with_rods);
                    for (i, &(v, x)) in motion.iter().enumerate() {
                        let acc = x + a_g;
                        let body = |data: &Data| data.dyn_.inertia[i].mul(&acc) + cross_force(&v, &data.dyn_.inertia[i].mul(&v));
                        let new = body(&with_rods) + with_rods.dyn_.f[i];
                        let reference = body(&rigid) + fluid_force_reference(&model, &rigid, i, &v, &x);
                        assert!((new - reference).amax() <= 1e-12 * reference.amax(), "{name} {i}: {new} {reference}");
                        total_inertia(&model, &mut with_rods.dyn_, i);
                        let total = with_rods.dyn_.ia[i];
                        let full = rigid.dyn_.inertia[i].matrix() + added_inertia(&model, &rigid, i);
                        assert!((total - full).amax() <= 1e-12 * full.amax(), "{name} {i}: {total} {full}");
                        checked += usize::from(model.dynamics().cylinder_ranges[i].1 > model.dynamics().cylinder_ranges[i].0);
                    }
                }
            }
        }
        assert!(checked > 10_000, "{checked}");
    }
}
