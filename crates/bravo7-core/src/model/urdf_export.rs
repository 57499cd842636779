//! URDF export: the model's kinematics, limits and inertials in URDF's own conventions, loadable by
//! bravo7, Pinocchio, MuJoCo and ROS.
//!
//! Layout: root link `base_link` (the world frame of the model, carrying the fixed base's bodies),
//! then per joint `i` a link `link{i}` whose frame is the joint's (z along the joint axis), with
//! the combined inertial of every body on that joint (about the COM, link axes, standard — URDF's —
//! tensor signs). Fixed children mark the model's own frames: `frame{i}` (link frame {i}) and `tool`;
//! a payload, when set, is folded into the last link's inertial. Infinite speed and effort limits are
//! written as 0 (URDF's "not specified", read back as none); a revolute joint without position
//! limits is `continuous`. Buoyancy, drag and friction have no URDF element and are not written.
//!
//! Collision geometry: every object of [`Model::collision_geometry`] on a frame of the arm is a
//! `<collision name="…">` of the fixed link that marks its frame (`frame0` for [`Frame::Base`],
//! `frame{i+1}` for [`Frame::Link`]`(i)`, `tool` for [`Frame::Tool`]), its `<origin xyz rpy>` the
//! object's placement itself (URDF's fixed-axis roll-pitch-yaw, `R = Rz(yaw) Ry(pitch) Rx(roll)`,
//! every number written in full), its `<geometry>` a `<sphere radius>`, `<cylinder radius length>`
//! (full length) or `<box size>` (full sides). URDF has no capsule: a capsule of radius `r` and
//! segment length `l` is written as exactly the same solid, the union of a cylinder (`r`, `l`) and
//! two spheres (`r`) at the segment's ends, named `{name}/cylinder`, `{name}/end0` (at `−l/2` along
//! the segment) and `{name}/end1` (`+l/2`). What URDF cannot hold is not written and is said so in
//! an XML comment after the header, by the object's index and shape (no name is written into a
//! comment): half-spaces and tank walls (no URDF primitive) and [`Frame::World`] objects (obstacles,
//! not part of the robot). The allowed pairs have no URDF element (an SRDF's `disable_collisions`
//! holds them: see [`to_srdf`]).
//!
//! Names: the model's and the joints' names are written as attribute values, escaped (`&`, `<`,
//! `>`, `"`, `'` and control characters as character references), so that any name reads back
//! unchanged; no name is written into a comment. The fixed joints get the names `frame{i}_fixed` and
//! `tool_fixed`, with `_` appended while a model joint already has the name. A model without a name
//! is written as `unnamed` (a URDF robot needs one). The importer's limits apply to what it reads
//! back: names of at most 1024 bytes, numbers of magnitude at most 1e9.

use std::collections::HashSet;
use std::fmt::Write;

use nalgebra::{IsometryMatrix3, Matrix3, Vector3};

use super::{Frame, Inertia, JointKind, Model};
use crate::collision::Shape;
use crate::model::dh::rot_z;

/// URDF's fixed-axis roll, pitch, yaw of `r` (`r = Rz(yaw) Ry(pitch) Rx(roll)`), rad, computed so
/// that the rotation rebuilt from them is `r` to rounding also near pitch = ±π/2: yaw from the first
/// column, then pitch and roll from `Rz(−yaw) r = Ry(pitch) Rx(roll)`, each an `atan2` of entries of
/// magnitude ~1. (nalgebra's `euler_angles` takes the pitch as an `asin`, which loses digits there:
/// a rotation 4e-5 rad from the lock came back 1.6e-12 off.)
fn rpy(r: &Matrix3<f64>) -> (f64, f64, f64) {
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    let (s, c) = yaw.sin_cos();
    // Rows of Rz(−yaw) r: [c s 0; −s c 0; 0 0 1] r.
    let m = |i: usize, j: usize| match i {
        0 => c * r[(0, j)] + s * r[(1, j)],
        1 => -s * r[(0, j)] + c * r[(1, j)],
        _ => r[(2, j)],
    };
    // Ry(p) Rx(ρ) = [cp, sp sρ, sp cρ; 0, cρ, −sρ; −sp, cp sρ, cp cρ].
    let pitch = (-m(2, 0)).atan2(m(0, 0));
    let roll = (-m(1, 2)).atan2(m(1, 1));
    (roll, pitch, yaw)
}

fn origin(x: &IsometryMatrix3<f64>) -> String {
    let (r, p, y) = rpy(x.rotation.matrix());
    let t = x.translation.vector;
    format!("<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>", t.x, t.y, t.z, r, p, y)
}

/// The `<collision>` elements of one object (three for a capsule), or `None` when URDF has no
/// element for its shape.
fn collision_elements(name: &str, placement: &IsometryMatrix3<f64>, shape: &Shape) -> Option<String> {
    let element = |name: &str, at: &IsometryMatrix3<f64>, geometry: String| {
        format!("\n    <collision name=\"{}\">{}<geometry>{geometry}</geometry></collision>", escaped(name), origin(at))
    };
    Some(match *shape {
        Shape::Sphere { radius } => element(name, placement, format!("<sphere radius=\"{radius}\"/>")),
        Shape::Cylinder { radius, length } => element(name, placement, format!("<cylinder radius=\"{radius}\" length=\"{length}\"/>")),
        Shape::Cuboid { size } => element(name, placement, format!("<box size=\"{} {} {}\"/>", size.x, size.y, size.z)),
        // The union of a cylinder over the segment and a sphere at each end is the capsule exactly.
        Shape::Capsule { radius, length } => {
            let end = |z: f64| placement * IsometryMatrix3::translation(0.0, 0.0, z);
            let sphere = format!("<sphere radius=\"{radius}\"/>");
            element(&format!("{name}/cylinder"), placement, format!("<cylinder radius=\"{radius}\" length=\"{length}\"/>"))
                + &element(&format!("{name}/end0"), &end(-0.5 * length), sphere.clone())
                + &element(&format!("{name}/end1"), &end(0.5 * length), sphere)
        }
        Shape::HalfSpace | Shape::TankWall { .. } => return None,
    })
}

/// The `<collision>` elements of every object on `frame`, in the geometry's order.
fn collisions(model: &Model, frame: Frame) -> String {
    model
        .collision_geometry()
        .objects()
        .iter()
        .filter(|o| o.frame == frame)
        .filter_map(|o| collision_elements(&o.name, &o.placement, &o.shape))
        .collect()
}

/// A fixed link: `<link name="{name}"/>`, or with its collisions.
fn frame_link(name: &str, collisions: String) -> String {
    if collisions.is_empty() {
        format!("<link name=\"{name}\"/>")
    } else {
        format!("<link name=\"{name}\">{collisions}\n  </link>")
    }
}

/// One sentence per collision object that URDF cannot hold (see the module docs), by index.
pub fn unwritten_collision_objects(model: &Model) -> Vec<String> {
    let mut notes = Vec::new();
    for (k, o) in model.collision_geometry().objects().iter().enumerate() {
        if o.frame == Frame::World {
            notes.push(format!(
                "collision object {k} (a {} on the world frame) is an obstacle, not part of the robot: not written",
                o.shape.kind()
            ));
        } else if o.shape.is_unbounded() {
            notes.push(format!("collision object {k} (a {}) has no URDF primitive: not written", o.shape.kind()));
        }
    }
    notes
}

/// Combined mass properties, about the combined COM, in the common frame (`None` without mass).
pub(super) fn combine(parts: &[Inertia]) -> Option<Inertia> {
    let mass: f64 = parts.iter().map(|p| p.mass).sum();
    if mass <= 0.0 {
        return None;
    }
    let com = parts.iter().fold(Vector3::zeros(), |c, p| c + p.com * p.mass) / mass;
    let origin_tensor = parts.iter().fold(Matrix3::zeros(), |t, p| t + p.inertia_origin());
    Some(Inertia::from_origin_tensor(mass, com, origin_tensor))
}

fn inertial(parts: &[Inertia]) -> String {
    let Some(i) = combine(parts) else { return String::new() };
    let t = &i.inertia_com;
    format!(
        "\n    <inertial><origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/><mass value=\"{}\"/><inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/></inertial>\n  ",
        i.com.x, i.com.y, i.com.z, i.mass, t[(0, 0)], t[(0, 1)], t[(0, 2)], t[(1, 1)], t[(1, 2)], t[(2, 2)]
    )
}

/// `text` as an XML attribute value (without the quotes), escaped as the URDF reader writes it.
pub(super) fn escaped(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    super::urdf::write_escaped(&mut out, text);
    out
}

/// `base`, or `base` with `_` appended until no name in `taken` is the same.
fn unused_name(base: String, taken: &HashSet<&str>) -> String {
    let mut name = base;
    while taken.contains(name.as_str()) {
        name.push('_');
    }
    name
}

fn limit_value(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// The model as a URDF document (see the module docs for the layout).
pub fn to_urdf(model: &Model) -> String {
    let mut s = String::new();
    let n = model.dof();
    let chain = model.chain();
    let taken: HashSet<&str> = model.joints().iter().map(|j| j.name.as_str()).collect();
    let fixed_name = |base: String| escaped(&unused_name(base, &taken));
    let name = if model.name().is_empty() { "unnamed" } else { model.name() };
    let _ = writeln!(s, "<?xml version=\"1.0\"?>\n<!-- Written by bravo7 {}. SI units. -->", env!("CARGO_PKG_VERSION"));
    for note in unwritten_collision_objects(model) {
        let _ = writeln!(s, "<!-- {note}. -->");
    }
    let _ = writeln!(s, "<robot name=\"{}\">", escaped(name));
    let base_parts: Vec<Inertia> =
        model.bodies().iter().filter(|b| b.joint.is_none()).map(|b| b.inertia.expressed_in(model.base())).collect();
    let _ = writeln!(s, "  <link name=\"base_link\">{}</link>", inertial(&base_parts));
    let _ = writeln!(
        s,
        "  {}\n  <joint name=\"{}\" type=\"fixed\"><parent link=\"base_link\"/><child link=\"frame0\"/>{}</joint>",
        frame_link("frame0", collisions(model, Frame::Base)),
        fixed_name("frame0_fixed".into()),
        origin(model.base())
    );
    for (i, joint) in model.joints().iter().enumerate() {
        let parts: Vec<Inertia> =
            model.bodies().iter().filter(|b| b.joint == Some(i)).map(|b| b.inertia.expressed_in(model.link_offset(i))).collect();
        let mut parts = parts;
        if i == n - 1 {
            if let Some(p) = &model.environment().payload {
                parts.push(p.inertia.expressed_in(model.tool_offset()));
            }
        }
        let _ = writeln!(s, "  <link name=\"link{}\">{}</link>", i + 1, inertial(&parts));
        let placement = if i == 0 { chain.first } else { chain.placement(i) };
        let joint_origin = placement * rot_z(chain.steps[i].theta_offset);
        let parent = if i == 0 { "base_link".to_string() } else { format!("link{i}") };
        let l = &joint.limits;
        let (kind, position) = match joint.kind {
            JointKind::Revolute if !l.lower.is_finite() && !l.upper.is_finite() => ("continuous", String::new()),
            JointKind::Revolute => ("revolute", format!(" lower=\"{}\" upper=\"{}\"", l.lower.max(-1e9), l.upper.min(1e9))),
            JointKind::Prismatic => ("prismatic", format!(" lower=\"{}\" upper=\"{}\"", l.lower.max(-1e9), l.upper.min(1e9))),
        };
        let _ = writeln!(
            s,
            "  <joint name=\"{}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"link{}\"/>{}<axis xyz=\"0 0 1\"/><limit{position} effort=\"{}\" velocity=\"{}\"/></joint>",
            escaped(&joint.name),
            i + 1,
            origin(&joint_origin),
            limit_value(l.effort),
            limit_value(l.velocity)
        );
        let _ = writeln!(
            s,
            "  {}\n  <joint name=\"{}\" type=\"fixed\"><parent link=\"link{}\"/><child link=\"frame{}\"/>{}</joint>",
            frame_link(&format!("frame{}", i + 1), collisions(model, Frame::Link(i))),
            fixed_name(format!("frame{}_fixed", i + 1)),
            i + 1,
            i + 1,
            origin(model.link_offset(i))
        );
    }
    let _ = writeln!(
        s,
        "  {}\n  <joint name=\"{}\" type=\"fixed\"><parent link=\"link{n}\"/><child link=\"tool\"/>{}</joint>",
        frame_link("tool", collisions(model, Frame::Tool)),
        fixed_name("tool_fixed".into()),
        origin(model.tool_offset())
    );
    s.push_str("</robot>\n");
    s
}

/// The name of the link [`to_urdf`] writes `frame`'s objects into (`None` for the world).
fn frame_link_name(frame: Frame) -> Option<String> {
    match frame {
        Frame::Base => Some("frame0".into()),
        Frame::Link(i) => Some(format!("frame{}", i + 1)),
        Frame::Tool => Some("tool".into()),
        Frame::World => None,
    }
}

/// The allowed pairs as an SRDF document for the links of [`to_urdf`]: a `<disable_collisions>`
/// for each pair of two different links between which *every* pair of objects written into the
/// URDF is allowed. SRDF works per link pair, bravo7 per object pair: a link pair with some pairs
/// allowed and some checked cannot be written exactly and is not (a reader checks all its pairs,
/// more than bravo7 does); a comment gives the number of such link pairs. Pairs of objects on one
/// link are not written (an SRDF reader such as Pinocchio's never checks objects on one body).
pub fn to_srdf(model: &Model) -> String {
    let geometry = model.collision_geometry();
    let objects = geometry.objects();
    // The links that receive objects, in the URDF's order, with the indices of their written objects.
    let mut links: Vec<(String, Vec<usize>)> = Vec::new();
    for (k, o) in objects.iter().enumerate() {
        let Some(link) = frame_link_name(o.frame) else { continue };
        if o.shape.is_unbounded() {
            continue;
        }
        match links.iter_mut().find(|(name, _)| *name == link) {
            Some((_, members)) => members.push(k),
            None => links.push((link, vec![k])),
        }
    }
    let mut s = String::new();
    let name = if model.name().is_empty() { "unnamed" } else { model.name() };
    let _ = writeln!(
        s,
        "<?xml version=\"1.0\"?>\n<!-- Written by bravo7 {}: the allowed collision pairs of the links of to_urdf(). -->",
        env!("CARGO_PKG_VERSION")
    );
    let (mut disabled, mut mixed) = (String::new(), 0);
    for (a, (link_a, in_a)) in links.iter().enumerate() {
        for (link_b, in_b) in &links[a + 1..] {
            let allowed = in_a.iter().flat_map(|&i| in_b.iter().map(move |&j| (i, j))).filter(|&(i, j)| geometry.is_allowed(i, j)).count();
            if allowed == in_a.len() * in_b.len() {
                let _ = writeln!(disabled, "  <disable_collisions link1=\"{link_a}\" link2=\"{link_b}\" reason=\"Allowed\"/>");
            } else if allowed > 0 {
                mixed += 1;
            }
        }
    }
    if mixed > 0 {
        let _ = writeln!(
            s,
            "<!-- {mixed} link pairs have some object pairs allowed and some checked: not written (SRDF is per link pair). -->"
        );
    }
    let _ = writeln!(s, "<robot name=\"{}\">", escaped(name));
    s.push_str(&disabled);
    s.push_str("</robot>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn rpy_rebuilds_the_rotation_to_rounding_also_near_the_gimbal_lock() {
        let mut worst: f64 = 0.0;
        let mut nalgebras: f64 = 0.0;
        for k in 0..2000 {
            let t = k as f64;
            let pitch = if k % 2 == 0 { std::f64::consts::FRAC_PI_2 - 10f64.powf(-(t % 9.0)) * 0.5 } else { (t * 0.37).sin() * 1.5 };
            let r = Rotation3::from_euler_angles((t * 1.3).sin() * 3.0, pitch * if k % 4 == 0 { -1.0 } else { 1.0 }, (t * 0.7).cos() * 3.0);
            let (a, b, c) = rpy(r.matrix());
            // Rz(yaw) Ry(pitch) Rx(roll), by hand.
            let back = Rotation3::from_axis_angle(&Vector3::z_axis(), c)
                * Rotation3::from_axis_angle(&Vector3::y_axis(), b)
                * Rotation3::from_axis_angle(&Vector3::x_axis(), a);
            worst = worst.max((back.matrix() - r.matrix()).amax());
            let (a, b, c) = r.euler_angles();
            nalgebras = nalgebras.max((Rotation3::from_euler_angles(a, b, c).matrix() - r.matrix()).amax());
        }
        assert!(worst < 1e-15, "{worst:e}");
        // Negative check: nalgebra's own angles are off near the lock (what this function avoids).
        assert!(nalgebras > 1e-12, "{nalgebras:e}");
    }
}
