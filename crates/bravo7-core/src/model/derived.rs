//! What the dynamics algorithms read, derived from a model's bodies and environment once per change
//! (crate-private: a cache, never serialised, rebuilt whenever the model is built or loaded).

use nalgebra::{IsometryMatrix3, Matrix3, Vector3};

use super::{Body, Environment, Inertia, JointFriction};

/// Cylinders computed side by side (`CylinderGroup`).
pub(crate) const LANES: usize = 4;

/// One body's hydrodynamic cylinder, in its joint frame, with the coefficients the algorithms use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Cylinder {
    pub joint: usize,
    /// The body's place among the bodies with a cylinder on a moving joint (model order): its
    /// columns in the regressor.
    pub hydro_slot: usize,
    pub center: Vector3<f64>,
    /// Unit axis.
    pub axis: Vector3<f64>,
    /// Distance of the two drag quadrature points from the centre, ±L/(2√3).
    pub gauss_offset: f64,
    /// Added mass normal to the axis, kg: `C_a ρ π r² L`.
    pub added_mass: f64,
    /// Added inertia about the normal axes through the centre, kg·m²: `C_a ρ π r² L³ / 12`.
    pub added_inertia: f64,
    /// Per quadrature point (half the length each): linear normal drag, N·s/m.
    pub linear: f64,
    /// Per quadrature point: quadratic normal drag, N·s²/m².
    pub quadratic_normal: f64,
    /// Per quadrature point: half the end-face drag, N·s²/m².
    pub quadratic_axial: f64,
    /// The same five values per unit coefficient (`C_a`, `C_a`, `c_lin`, `C_D`, `C_ax`): what each
    /// coefficient multiplies, for the regressor.
    pub per_unit: CylinderUnits,
}

/// A cylinder's added mass, added inertia and drags per unit of their coefficient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CylinderUnits {
    pub added_mass: f64,
    pub added_inertia: f64,
    pub linear: f64,
    pub quadratic_normal: f64,
    pub quadratic_axial: f64,
}

/// Up to [`LANES`] cylinders side by side (structure of arrays), for the water's forces
/// (`dynamics::fluid`): their joints and the coefficients the forces use (their geometry is in
/// `DynamicsCache::cylinders`). Unused lanes (`lane >= count`) have zero coefficients and are never
/// read back.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CylinderGroup {
    /// How many lanes hold a cylinder.
    pub count: usize,
    pub joint: [usize; LANES],
    pub gauss_offset: [f64; LANES],
    pub added_mass: [f64; LANES],
    pub linear: [f64; LANES],
    pub quadratic_normal: [f64; LANES],
    /// Twice `Cylinder::quadratic_axial`: both Gauss points' end-face drag.
    pub quadratic_axial_both: [f64; LANES],
    /// The cylinders' centres (m) and unit axes in their joints' frames, `[coordinate][lane]`: the
    /// geometry of the dynamics that run in the joint frames (RNEA), constant.
    pub center: [[f64; LANES]; 3],
    pub axis: [[f64; LANES]; 3],
}

impl CylinderGroup {
    /// `cylinders` (at most [`LANES`]) side by side.
    fn new(cylinders: &[Cylinder]) -> Self {
        let lane = |f: &dyn Fn(&Cylinder) -> f64| std::array::from_fn(|l| cylinders.get(l).map_or(0.0, f));
        CylinderGroup {
            count: cylinders.len(),
            joint: std::array::from_fn(|l| cylinders.get(l).map_or(0, |c| c.joint)),
            gauss_offset: lane(&|c| c.gauss_offset),
            added_mass: lane(&|c| c.added_mass),
            linear: lane(&|c| c.linear),
            quadratic_normal: lane(&|c| c.quadratic_normal),
            quadratic_axial_both: lane(&|c| 2.0 * c.quadratic_axial),
            center: std::array::from_fn(|e| lane(&|c| c.center[e])),
            axis: std::array::from_fn(|e| lane(&|c| c.axis[e])),
        }
    }
}

/// Per-joint parameters of the dynamics, in joint frames, derived from the model and its environment.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct JointDynamics {
    /// Rigid inertia of every body on the joint (and the payload on the last), joint frame.
    pub rigid_mass: f64,
    pub rigid_h: Vector3<f64>,
    pub rigid_i: Matrix3<f64>,
    /// ρ · Σ V (kg) and ρ · Σ V b (kg·m), joint frame.
    pub buoyancy_mass: f64,
    pub buoyancy_moment: Vector3<f64>,
    /// The rigid inertia plus the rigid part of its cylinders' added mass, joint frame. A cylinder's
    /// added mass (centre `c`, unit axis `a`, `m_a` normal to the axis, `I_a` about the normal axes)
    /// is exactly a thin rod (mass `m_a` at `c`, `I_c = I_a (E − aaᵀ)`) minus `m_a ℓ ℓᵀ`, with the
    /// line `ℓ = [a; c × a]`: the rod's part folds into this constant inertia, so the mass matrix runs
    /// the rigid algorithm on it and only rank-1 terms remain per cylinder. Equal to the rigid
    /// inertia in air.
    pub inertial_mass: f64,
    pub inertial_h: Vector3<f64>,
    pub inertial_i: Matrix3<f64>,
    /// The rods' mass `Σ m_a` (kg) and first moment `Σ m_a c` (kg·m), joint frame: what RNEA and ABA,
    /// running on the inertial inertia, must take back from its response to the gravity
    /// acceleration and, in a current, from its velocity product (see `dynamics::fluid`).
    pub rod_mass: f64,
    pub rod_h: Vector3<f64>,
    /// Buoyancy plus the rods' mass: `buoyancy_mass + rod_mass` (kg) and `buoyancy_moment + rod_h`
    /// (kg·m), joint frame — one static force `[m g; h × g]` for RNEA and ABA in a fluid.
    pub lift_mass: f64,
    pub lift_moment: Vector3<f64>,
    pub friction: JointFriction,
    pub armature: f64,
}

/// Everything the dynamics algorithms read, derived once per change of environment.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct DynamicsCache {
    pub joints: Vec<JointDynamics>,
    /// Hydrodynamic cylinders sorted by joint; `cylinder_ranges[j]` is joint `j`'s slice of them.
    pub cylinders: Vec<Cylinder>,
    pub cylinder_ranges: Vec<(usize, usize)>,
    /// The same cylinders in groups of [`LANES`], in order.
    pub cylinder_groups: Vec<CylinderGroup>,
    /// The most cylinders a model with these bodies can have (one per body on a joint, in any medium):
    /// what a workspace makes room for, so that one made in air serves the same arm in water, with
    /// its cylinders, payload or parameters changed (`with_bodies` makes other bodies: a workspace
    /// for those is made anew).
    pub cylinder_capacity: usize,
    /// Whether the medium is a fluid (density > 0).
    pub water: bool,
    pub gravity: Vector3<f64>,
    pub current: Vector3<f64>,
    /// Whether the fluid moves (a fluid with a non-zero current).
    pub flowing: bool,
}

/// Builds the per-joint parameters. `bodies` are (joint, joint ← body data frame, body).
pub(crate) fn derive(
    dof: usize,
    bodies: &[(usize, IsometryMatrix3<f64>, &Body)],
    payload_frame: &IsometryMatrix3<f64>,
    env: &Environment,
) -> DynamicsCache {
    let rho = env.medium.density;
    let mut joints: Vec<JointDynamics> = (0..dof)
        .map(|i| JointDynamics {
            rigid_mass: 0.0,
            rigid_h: Vector3::zeros(),
            rigid_i: Matrix3::zeros(),
            buoyancy_mass: 0.0,
            buoyancy_moment: Vector3::zeros(),
            inertial_mass: 0.0,
            inertial_h: Vector3::zeros(),
            inertial_i: Matrix3::zeros(),
            rod_mass: 0.0,
            rod_h: Vector3::zeros(),
            lift_mass: 0.0,
            lift_moment: Vector3::zeros(),
            friction: if env.friction_enabled { env.friction[i] } else { JointFriction::NONE },
            armature: if env.armature_enabled { env.armature[i] } else { 0.0 },
        })
        .collect();
    let mut cylinders = Vec::new();
    fn add_mass(
        joints: &mut [JointDynamics],
        rho: f64,
        j: usize,
        inertia: &Inertia,
        volume: f64,
        cob: &Vector3<f64>,
        x: &IsometryMatrix3<f64>,
    ) {
        let local = inertia.expressed_in(x);
        let jd = &mut joints[j];
        jd.rigid_mass += local.mass;
        jd.rigid_h += local.com * local.mass;
        jd.rigid_i += local.inertia_origin();
        let b = x * nalgebra::Point3::from(*cob);
        jd.buoyancy_mass += rho * volume;
        jd.buoyancy_moment += b.coords * (rho * volume);
    }
    let mut hydro_slot = 0;
    for (j, x, body) in bodies {
        add_mass(&mut joints, rho, *j, &body.inertia, body.volume, &body.center_of_buoyancy, x);
        if let Some(h) = &body.hydrodynamics {
            if rho > 0.0 {
                let h = h.expressed_in(x);
                let (r, l) = (h.radius, h.length);
                let section = std::f64::consts::PI * r * r;
                let per_unit = CylinderUnits {
                    added_mass: rho * section * l,
                    added_inertia: rho * section * l.powi(3) / 12.0,
                    linear: l / 2.0,
                    quadratic_normal: 0.5 * rho * 2.0 * r * l / 2.0,
                    quadratic_axial: 0.5 * 0.5 * rho * section,
                };
                cylinders.push(Cylinder {
                    joint: *j,
                    hydro_slot,
                    center: h.center,
                    axis: h.axis.normalize(),
                    gauss_offset: l / (2.0 * 3f64.sqrt()),
                    added_mass: h.added_mass * per_unit.added_mass,
                    added_inertia: h.added_mass * per_unit.added_inertia,
                    linear: h.drag_linear * per_unit.linear,
                    quadratic_normal: h.drag_normal * per_unit.quadratic_normal,
                    quadratic_axial: h.drag_axial * per_unit.quadratic_axial,
                    per_unit,
                });
            }
            hydro_slot += 1;
        }
    }
    if let Some(p) = &env.payload {
        add_mass(&mut joints, rho, dof - 1, &p.inertia, p.volume, &p.center_of_buoyancy, payload_frame);
    }
    for jd in &mut joints {
        (jd.inertial_mass, jd.inertial_h, jd.inertial_i) = (jd.rigid_mass, jd.rigid_h, jd.rigid_i);
    }
    for c in &cylinders {
        // The cylinder's rod: mass m_a at c, I_c = I_a (E − aaᵀ), added about the joint origin.
        let jd = &mut joints[c.joint];
        jd.inertial_mass += c.added_mass;
        jd.inertial_h += c.center * c.added_mass;
        jd.inertial_i +=
            (Matrix3::identity() - c.axis * c.axis.transpose()) * c.added_inertia + super::inertia::parallel_axis(c.added_mass, &c.center);
        jd.rod_mass += c.added_mass;
        jd.rod_h += c.center * c.added_mass;
    }
    for jd in &mut joints {
        (jd.lift_mass, jd.lift_moment) = (jd.buoyancy_mass + jd.rod_mass, jd.buoyancy_moment + jd.rod_h);
    }
    cylinders.sort_by_key(|c| c.joint);
    let cylinder_ranges =
        (0..dof).map(|j| (cylinders.partition_point(|c| c.joint < j), cylinders.partition_point(|c| c.joint <= j))).collect();
    let cylinder_groups = cylinders.chunks(LANES).map(CylinderGroup::new).collect();
    DynamicsCache {
        joints,
        cylinders,
        cylinder_ranges,
        cylinder_groups,
        cylinder_capacity: bodies.len(),
        water: rho > 0.0,
        gravity: env.medium.gravity,
        current: env.medium.current,
        flowing: rho > 0.0 && env.medium.current != Vector3::zeros(),
    }
}
