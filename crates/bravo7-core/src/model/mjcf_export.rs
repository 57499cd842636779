//! MJCF export: the model as a MuJoCo document — kinematics, limits, inertials, armature, joint
//! friction, actuators, gravity and buoyancy — loadable by the `mujoco` Python package
//! (`mujoco.MjModel.from_xml_string`). See `docs/mujoco.md` for what MuJoCo can and cannot
//! represent of bravo7's water model.
//!
//! Layout (all lengths m, masses kg, inertias kg·m², angles rad; `<compiler angle="radian"
//! inertiafromgeom="false">`, so only the written inertials count, never the geoms):
//! - `<option>`: `timestep` [`TIMESTEP`], `integrator="implicitfast"` (implicit in the joint damping,
//!   as bravo7's `implicit_euler`: `bravo7_mk2`'s 20.6 N·m·s/rad is stiff for explicit steps at 1 ms),
//!   `gravity` and `wind` (= the current) from the medium, world axes; `density` the medium's,
//!   `viscosity` [`WATER_VISCOSITY`] when the density is > 0, else 0.
//! - A static body `base_link` at the world origin (the world frame of the model) with the fixed
//!   base's bodies as its inertial and the site `frame0` at the model's base (frame {0}).
//! - Per joint `i` (1-based) a body `link{i}` whose frame is the joint frame (z along the joint axis,
//!   placement including the joint's angle offset), nested in its parent's body, with one `hinge`
//!   (revolute) or `slide` (prismatic) joint about/along its z, named as the model's joint. Its
//!   `<inertial pos fullinertia mass>` is the combined inertial of every body on the joint (and, on
//!   the last, the payload): COM in the body frame, tensor about the COM in the body axes, standard
//!   (negative-product) signs, MuJoCo's order `ixx iyy izz ixy ixz iyz`. A joint that moves no mass
//!   (a kinematic model) gets a placeholder of 1e-9 kg and 1e-12 kg·m², without which MuJoCo refuses
//!   the model. The site `frame{i}` marks
//!   link frame {i}; the site `tool` the tool frame.
//! - Joint `range` from the position limits (`limited="false"` unless both are finite); `armature`
//!   the model's armature (0 when switched off), which MuJoCo adds to the mass-matrix diagonal as
//!   bravo7 does; `damping` the viscous friction `B` (MuJoCo's passive `−B q̇`, the same law);
//!   `frictionloss` the Coulomb friction `F_c` (both 0 when friction is switched off). MuJoCo's
//!   frictionloss is a constraint-based hard dry friction (it holds a joint at rest up to `F_c`),
//!   not bravo7's smooth `F_c tanh(q̇ / v_s)`: the two agree only away from rest.
//! - One `<motor>` per joint, `gear="1"` (control = joint torque, N·m, or force, N), `ctrlrange`
//!   ±effort limit, `ctrllimited` only when the limit is finite.
//! - Buoyancy (a medium with density ρ > 0): MuJoCo's fluid models have no buoyancy. Per joint whose
//!   bodies displace a volume `V` (centre of buoyancy `b`, volume-weighted over the bodies and the
//!   payload), a welded child body `buoyancy{i}` at `b` with a small mass `μ` taken out of the
//!   joint's inertial (the sum of the two is the joint's inertial exactly, weight included) and
//!   `gravcomp = ρV/μ`: its gravity-compensation force `−ρ V g` at `b` is bravo7's buoyancy exactly.
//!   (`μ` starts at 10⁻³ of the joint's mass and is halved until what is left is a physical
//!   inertial; a joint without mass, or where no `μ` does, gets no buoyancy body.)
//! - Drag and added mass: each body's hydrodynamic cylinder as a `cylinder` geom (`contype` and
//!   `conaffinity` 0: no contacts) with `fluidshape="ellipsoid"` and `fluidcoef="0.5 0.25 1.5 0 0"`
//!   (MuJoCo's default drag coefficients, its lift terms off); a moving body without one gets a
//!   1 mm sphere with `fluidcoef` all 0, so that MuJoCo's inertia-box drag is not applied to it.
//!   MuJoCo's ellipsoid model is not bravo7's strip-theory cylinder (see docs/mujoco.md).
//! - Collision geometry: every object of [`Model::collision_geometry`] is a geom `collision{k}`
//!   (`k` its index) in the body its frame rides on (`base_link` for [`Frame::Base`], `link{i+1}` for
//!   [`Frame::Link`]`(i)`, the last link for [`Frame::Tool`], the worldbody for [`Frame::World`]),
//!   its `pos`/`quat` the object's pose in that body: `sphere` (size = radius), `capsule` (radius,
//!   half the segment's length: MuJoCo's capsule is bravo7's), `cylinder` (radius, half-length), `box`
//!   (half sides), and a half-space on the world or the base as a `plane` (MuJoCo's planes collide
//!   as the half-space `z ≤ 0` of their frame, normal `+z`; `size="0 0 0.1"`, drawn infinite).
//!   `group="3"` (not drawn by default), `contype` and `conaffinity` 0 (no contact from MuJoCo's
//!   body filter), and one explicit `<contact><pair>` per checked pair of written objects: MuJoCo
//!   makes contacts for exactly bravo7's checked pairs (a body-pair `<exclude>` could not express a
//!   pair allowed while another between the same bodies is checked). What MJCF cannot hold is said
//!   in an XML comment by the object's index: a tank wall (no MuJoCo primitive; a mesh would only
//!   approximate it) and a half-space on a moving link (MuJoCo allows planes only on static bodies).
//!
//! Names: the model's and the joints' (and so the motors') names are written as attribute values,
//! escaped as [`super::urdf_export`] does. Bodies, sites and geoms get generated names (`base_link`,
//! `link{i}`, `buoyancy{i}`, `frame{i}`, `tool`, `cylinder{k}` for body `k`, `fluid{i}`), which
//! cannot clash: MuJoCo keeps one namespace per kind of element. A model without a name is written
//! as `unnamed`.

use std::fmt::Write;

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, UnitQuaternion, Vector3};

use super::urdf_export::{combine, escaped};
use super::{Frame, Inertia, JointKind, Model};
use crate::collision::Shape;
use crate::model::dh::rot_z;

/// The `<option timestep>` written, s: bravo7's default control period.
pub const TIMESTEP: f64 = 1e-3;

/// The `<option viscosity>` written for a medium with density > 0, Pa·s: water at 20 °C. bravo7's
/// drag has no viscosity; MuJoCo uses it only in its small viscous (Stokes) terms.
pub const WATER_VISCOSITY: f64 = 1.0e-3;

/// Mass (kg) and principal moments (kg·m²) written for a joint that moves no mass (a kinematic
/// model): MuJoCo refuses a moving body without them.
const PLACEHOLDER_MASS: f64 = 1e-9;
const PLACEHOLDER_INERTIA: f64 = 1e-12;

/// Radius of the sphere whose inertia the `buoyancy{i}` bodies carry, and of the `fluid{i}`
/// placeholder geoms, m: small, so that nothing MuJoCo derives from them matters.
const SMALL_RADIUS: f64 = 1e-3;

fn vec3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", v.x, v.y, v.z)
}

/// `pos="…" quat="…"` of a transform (parent ← child), MuJoCo's quaternion order `w x y z`.
fn pose(x: &IsometryMatrix3<f64>) -> String {
    format!("pos=\"{}\" quat=\"{}\"", vec3(&x.translation.vector), quat(&x.rotation))
}

fn quat(r: &Rotation3<f64>) -> String {
    let q = UnitQuaternion::from_rotation_matrix(r);
    format!("{} {} {} {}", q.w, q.i, q.j, q.k)
}

fn inertial(i: &Inertia) -> String {
    let t = &i.inertia_com;
    format!(
        "<inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>",
        vec3(&i.com),
        i.mass,
        t[(0, 0)],
        t[(1, 1)],
        t[(2, 2)],
        t[(0, 1)],
        t[(0, 2)],
        t[(1, 2)]
    )
}

/// The joint's inertial split into the part left on the joint body and a small body at the centre
/// of buoyancy `cob` (its inertial in its own frame, at `cob`), whose sum is `total` exactly; `None`
/// when no split leaves a physical joint body.
fn split_for_buoyancy(total: &Inertia, cob: &Vector3<f64>) -> Option<(Inertia, Inertia)> {
    let mut mu = 1e-3 * total.mass;
    for _ in 0..40 {
        let small_tensor = Matrix3::identity() * (0.4 * mu * SMALL_RADIUS * SMALL_RADIUS);
        let small = Inertia::new(mu, *cob, small_tensor);
        let mass = total.mass - mu;
        let com = (total.com * total.mass - cob * mu) / mass;
        let rest = Inertia::from_origin_tensor(mass, com, total.inertia_origin() - small.inertia_origin());
        if rest.validate("joint body").is_ok() {
            return Some((rest, Inertia::new(mu, Vector3::zeros(), small_tensor)));
        }
        mu *= 0.5;
    }
    None
}

/// A placeholder geom that makes MuJoCo use its ellipsoid fluid model (with every coefficient 0)
/// for a body, instead of its inertia-box model.
fn null_fluid_geom(name: &str) -> String {
    format!(
        "<geom name=\"{name}\" type=\"sphere\" size=\"{SMALL_RADIUS}\" contype=\"0\" conaffinity=\"0\" group=\"3\" fluidshape=\"ellipsoid\" fluidcoef=\"0 0 0 0 0\"/>"
    )
}

/// The `<geom>` of collision object `k` at `at` (body ← shape), or `None` when MJCF cannot hold it
/// there (`on_static_body`: the worldbody or `base_link`, where planes are allowed).
fn collision_geom(k: usize, at: &IsometryMatrix3<f64>, shape: &Shape, on_static_body: bool) -> Option<String> {
    let (kind, size) = match *shape {
        Shape::Sphere { radius } => ("sphere", format!("{radius}")),
        Shape::Capsule { radius, length } => ("capsule", format!("{radius} {}", 0.5 * length)),
        Shape::Cylinder { radius, length } => ("cylinder", format!("{radius} {}", 0.5 * length)),
        Shape::Cuboid { size } => ("box", vec3(&(0.5 * size))),
        Shape::HalfSpace if on_static_body => ("plane", "0 0 0.1".to_string()),
        Shape::HalfSpace | Shape::TankWall { .. } => return None,
    };
    Some(format!("<geom name=\"collision{k}\" type=\"{kind}\" size=\"{size}\" {} contype=\"0\" conaffinity=\"0\" group=\"3\"/>", pose(at)))
}

/// Where [`to_mjcf`] writes collision object `k`: the body (`None` the worldbody, `Some(0)`
/// `base_link`, `Some(i + 1)` `link{i+1}`) and the object's pose in it; `None` when it is not
/// written.
fn collision_body(model: &Model, k: usize) -> Option<(Option<usize>, IsometryMatrix3<f64>, String)> {
    let o = &model.collision_geometry().objects()[k];
    let (body, at) = match o.frame {
        Frame::World => (None, o.placement),
        Frame::Base => (Some(0), model.base() * o.placement),
        Frame::Link(i) => (Some(i + 1), model.link_offset(i) * o.placement),
        Frame::Tool => (Some(model.dof()), model.tool_offset() * o.placement),
    };
    let on_static_body = matches!(body, None | Some(0));
    collision_geom(k, &at, &o.shape, on_static_body).map(|g| (body, at, g))
}

/// The geoms of the collision objects written into `body` (see [`collision_body`]), one per line.
fn collision_geoms(model: &Model, body: Option<usize>, indent: &str) -> String {
    let mut s = String::new();
    for k in 0..model.collision_geometry().len() {
        if let Some((b, _, geom)) = collision_body(model, k) {
            if b == body {
                let _ = writeln!(s, "{indent}{geom}");
            }
        }
    }
    s
}

/// The model as an MJCF (MuJoCo XML) document (see the module docs for the layout).
pub fn to_mjcf(model: &Model) -> String {
    let mut s = String::new();
    let n = model.dof();
    let chain = model.chain();
    let env = model.environment();
    let medium = &env.medium;
    let rho = medium.density;
    let name = if model.name().is_empty() { "unnamed" } else { model.name() };
    let _ = writeln!(s, "<mujoco model=\"{}\">", escaped(name));
    let _ = writeln!(s, "  <!-- Written by bravo7 {}. SI units; see docs/mujoco.md. -->", env!("CARGO_PKG_VERSION"));
    for (k, o) in model.collision_geometry().objects().iter().enumerate() {
        if collision_body(model, k).is_none() {
            let why = match o.shape {
                Shape::TankWall { .. } => "has no MuJoCo primitive",
                _ => "is on a moving body, where MuJoCo allows no plane",
            };
            let _ = writeln!(s, "  <!-- collision object {k} (a {}) {why}: not written. -->", o.shape.kind());
        }
    }
    let _ = writeln!(s, "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>");
    let viscosity = if rho > 0.0 { WATER_VISCOSITY } else { 0.0 };
    let _ = writeln!(
        s,
        "  <option timestep=\"{TIMESTEP}\" integrator=\"implicitfast\" gravity=\"{}\" density=\"{rho}\" viscosity=\"{viscosity}\" wind=\"{}\"/>",
        vec3(&medium.gravity),
        vec3(&medium.current)
    );
    s.push_str("  <worldbody>\n");
    s.push_str(&collision_geoms(model, None, "    "));
    s.push_str("    <body name=\"base_link\">\n");
    let base_parts: Vec<Inertia> =
        model.bodies().iter().filter(|b| b.joint.is_none()).map(|b| b.inertia.expressed_in(model.base())).collect();
    if let Some(i) = combine(&base_parts) {
        let _ = writeln!(s, "      {}", inertial(&i));
    }
    let _ = writeln!(s, "      <site name=\"frame0\" {} size=\"0.005\"/>", pose(model.base()));
    s.push_str(&collision_geoms(model, Some(0), "      "));
    for (i, joint) in model.joints().iter().enumerate() {
        let indent = "  ".repeat(i + 3);
        let offset = model.link_offset(i);
        let on_joint: Vec<(usize, &super::Body)> = model.bodies().iter().enumerate().filter(|(_, b)| b.joint == Some(i)).collect();
        let mut parts: Vec<Inertia> = on_joint.iter().map(|(_, b)| b.inertia.expressed_in(offset)).collect();
        // Displaced volumes and their moments (m³, m⁴), joint frame.
        let (mut volume, mut moment) = (0.0, Vector3::zeros());
        for (_, b) in &on_joint {
            volume += b.volume;
            moment += (offset * nalgebra::Point3::from(b.center_of_buoyancy)).coords * b.volume;
        }
        if i == n - 1 {
            if let Some(p) = &env.payload {
                parts.push(p.inertia.expressed_in(model.tool_offset()));
                volume += p.volume;
                moment += (model.tool_offset() * nalgebra::Point3::from(p.center_of_buoyancy)).coords * p.volume;
            }
        }
        let total = combine(&parts);
        let split = match &total {
            Some(t) if rho > 0.0 && volume > 0.0 => split_for_buoyancy(t, &(moment / volume)).map(|sp| (sp, moment / volume)),
            _ => None,
        };
        let placement = if i == 0 { chain.first } else { chain.placement(i) };
        let joint_frame = placement * rot_z(chain.steps[i].theta_offset);
        let _ = writeln!(s, "{indent}<body name=\"link{}\" {}>", i + 1, pose(&joint_frame));
        match (&split, &total) {
            (Some(((rest, _), _)), _) => {
                let _ = writeln!(s, "{indent}  {}", inertial(rest));
            }
            (None, Some(t)) => {
                let _ = writeln!(s, "{indent}  {}", inertial(t));
            }
            // MuJoCo refuses a moving body without mass and inertia (a kinematic model's).
            (None, None) => {
                let _ = writeln!(s, "{indent}  <inertial pos=\"0 0 0\" mass=\"{PLACEHOLDER_MASS}\" diaginertia=\"{PLACEHOLDER_INERTIA} {PLACEHOLDER_INERTIA} {PLACEHOLDER_INERTIA}\"/>");
            }
        }
        let l = &joint.limits;
        let kind = match joint.kind {
            JointKind::Revolute => "hinge",
            JointKind::Prismatic => "slide",
        };
        let range = if l.lower.is_finite() && l.upper.is_finite() {
            format!("limited=\"true\" range=\"{} {}\"", l.lower, l.upper)
        } else {
            "limited=\"false\"".to_string()
        };
        let (armature, friction) = (
            if env.armature_enabled { env.armature[i] } else { 0.0 },
            if env.friction_enabled { env.friction[i] } else { super::JointFriction::NONE },
        );
        let _ = writeln!(
            s,
            "{indent}  <joint name=\"{}\" type=\"{kind}\" pos=\"0 0 0\" axis=\"0 0 1\" {range} armature=\"{armature}\" damping=\"{}\" frictionloss=\"{}\"/>",
            escaped(&joint.name),
            friction.viscous,
            friction.coulomb
        );
        let _ = writeln!(s, "{indent}  <site name=\"frame{}\" {} size=\"0.005\"/>", i + 1, pose(offset));
        let mut cylinders = 0;
        for (k, b) in &on_joint {
            let Some(h) = &b.hydrodynamics else { continue };
            if !(h.length > 0.0 && h.radius > 0.0) {
                continue;
            }
            let h = h.expressed_in(offset);
            let axis = h.axis.normalize();
            let rotation = UnitQuaternion::rotation_between(&Vector3::z(), &axis)
                .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
            let _ = writeln!(
                s,
                "{indent}  <geom name=\"cylinder{k}\" type=\"cylinder\" size=\"{} {}\" pos=\"{}\" quat=\"{}\" contype=\"0\" conaffinity=\"0\" group=\"1\" fluidshape=\"ellipsoid\" fluidcoef=\"0.5 0.25 1.5 0 0\"/>",
                h.radius,
                0.5 * h.length,
                vec3(&h.center),
                quat(&rotation.to_rotation_matrix())
            );
            cylinders += 1;
        }
        s.push_str(&collision_geoms(model, Some(i + 1), &format!("{indent}  ")));
        if cylinders == 0 {
            let _ = writeln!(s, "{indent}  {}", null_fluid_geom(&format!("fluid{}", i + 1)));
        }
        if let Some(((_, small), cob)) = &split {
            // The small body's own weight is part of the joint's (the split is exact): its gravcomp force
            // `gravcomp · μ · (−g)` is the buoyancy alone.
            let gravcomp = rho * volume / small.mass;
            let _ = writeln!(s, "{indent}  <body name=\"buoyancy{}\" pos=\"{}\" gravcomp=\"{gravcomp}\">", i + 1, vec3(cob));
            let _ = writeln!(s, "{indent}    {}", inertial(small));
            let _ = writeln!(s, "{indent}    {}", null_fluid_geom(&format!("fluid_buoyancy{}", i + 1)));
            let _ = writeln!(s, "{indent}  </body>");
        }
        if i == n - 1 {
            let _ = writeln!(s, "{indent}  <site name=\"tool\" {} size=\"0.005\"/>", pose(model.tool_offset()));
        }
    }
    for i in (0..n).rev() {
        let _ = writeln!(s, "{}</body>", "  ".repeat(i + 3));
    }
    s.push_str("    </body>\n  </worldbody>\n");
    let geometry = model.collision_geometry();
    let pairs: Vec<(usize, usize)> =
        geometry.checked_pairs().filter(|&(i, j)| collision_body(model, i).is_some() && collision_body(model, j).is_some()).collect();
    if !pairs.is_empty() {
        s.push_str("  <contact>\n");
        for (i, j) in pairs {
            let _ = writeln!(s, "    <pair geom1=\"collision{i}\" geom2=\"collision{j}\"/>");
        }
        s.push_str("  </contact>\n");
    }
    s.push_str("  <actuator>\n");
    for joint in model.joints() {
        let effort = joint.limits.effort;
        let limit = if effort.is_finite() {
            format!("ctrllimited=\"true\" ctrlrange=\"{} {effort}\"", -effort)
        } else {
            "ctrllimited=\"false\"".to_string()
        };
        let name = escaped(&joint.name);
        let _ = writeln!(s, "    <motor name=\"{name}\" joint=\"{name}\" gear=\"1\" {limit}/>");
    }
    s.push_str("  </actuator>\n</mujoco>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{presets, Medium};

    fn elements<'a>(e: &'a xml::Element, name: &str, out: &mut Vec<&'a xml::Element>) {
        if e.name == name {
            out.push(e);
        }
        for c in &e.children {
            if let xml::Xml::ElementNode(c) = c {
                elements(c, name, out);
            }
        }
    }

    #[test]
    fn every_preset_is_well_formed_with_one_joint_and_motor_per_joint() {
        for name in ["thesis", "bravo7", "bravo7_mk2"] {
            let model = presets::by_name(name).unwrap().unwrap().with_name("a&b<\"'>");
            for medium in [Medium::air(), Medium::fresh_water()] {
                let model = model.clone().with_medium(medium).unwrap();
                let root: xml::Element = model.to_mjcf().parse().unwrap();
                assert_eq!(root.get_attribute("model", None), Some("a&b<\"'>"));
                let (mut joints, mut motors, mut buoyancy) = (vec![], vec![], vec![]);
                elements(&root, "joint", &mut joints);
                elements(&root, "motor", &mut motors);
                elements(&root, "body", &mut buoyancy);
                buoyancy.retain(|b| b.get_attribute("gravcomp", None).is_some());
                assert_eq!(joints.len(), model.dof());
                assert_eq!(motors.len(), model.dof());
                let names: Vec<_> = joints.iter().map(|j| j.get_attribute("name", None).unwrap().to_string()).collect();
                let expected: Vec<_> = model.joints().iter().map(|j| j.name.clone()).collect();
                assert_eq!(names, expected);
                // In water, one buoyancy body per joint that displaces fluid; none in air.
                let displacing = (0..model.dof()).filter(|&i| model.bodies().iter().any(|b| b.joint == Some(i) && b.volume > 0.0)).count();
                assert_eq!(buoyancy.len(), if medium.density > 0.0 { displacing } else { 0 }, "{name}");
            }
        }
    }

    #[test]
    fn the_buoyancy_split_adds_up_to_the_joints_inertial() {
        let total =
            Inertia::new(2.0, Vector3::new(0.1, -0.05, 0.2), Matrix3::new(0.03, 0.001, -0.002, 0.001, 0.04, 0.003, -0.002, 0.003, 0.05));
        let cob = Vector3::new(0.12, -0.02, 0.15);
        let (rest, small) = split_for_buoyancy(&total, &cob).unwrap();
        let small_here = Inertia { com: cob, ..small };
        let sum = combine(&[rest, small_here]).unwrap();
        assert!((sum.mass - total.mass).abs() < 1e-15);
        assert!((sum.com - total.com).norm() < 1e-15);
        assert!((sum.inertia_com - total.inertia_com).amax() < 1e-15);
        assert!(small.mass > 0.0 && small.mass <= 1e-3 * total.mass);
    }
}
