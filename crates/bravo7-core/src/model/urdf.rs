//! URDF import: a [`Model`] for the chain between a base link and a tip link.
//!
//! - Joints on the path: `revolute`, `continuous` (wrapping, no position limits), `prismatic`, `fixed`
//!   (folded into the neighbouring placements). `floating`, `planar`, `spherical` and `mimic` joints on
//!   the path are errors.
//! - `<origin xyz rpy>`: `T = Trans(xyz) · Rz(yaw) · Ry(pitch) · Rx(roll)`; any non-zero `<axis>`.
//! - Link frame {i} of the model is the child link of the `i`-th moving joint; frame {0} is the base
//!   link; the tool frame is the tip link.
//! - `<inertial>` of every link rigidly attached (through fixed joints) to a link of the path becomes
//!   a body on the nearest moving joint upstream (or the fixed base). Links hanging off the path
//!   through moving joints (e.g. gripper fingers) are not part of the chain and are skipped, listed in
//!   the import notes. Links with zero mass carry no body.
//! - Limits: `effort="0"` or `velocity="0"` — what kinematic-only URDFs (the manufacturer's among
//!   them) write when they give no value — is read as "no limit" (`+inf`) and listed in the notes.
//! - A joint or inertial with repeated, *identical* `<origin>` elements (the manufacturer's files have
//!   such a slip) keeps one, with a note; repeated origins that differ are an error.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Vector3};

use super::{Body, Inertia, JointKind, JointLimits, JointSpec, Model, ModelBuilder};
use crate::error::{Error, Result};

/// A model read from URDF and what the reader had to note about the file.
#[derive(Debug, Clone)]
pub struct UrdfImport {
    /// The model.
    pub model: Model,
    /// Human-readable notes (repeated origins dropped, zero limits read as none, skipped branches).
    pub notes: Vec<String>,
}

/// Reads a URDF document; see [`import_urdf_str`].
pub fn from_urdf_str(xml: &str, base_link: Option<&str>, tip_link: Option<&str>) -> Result<Model> {
    import_urdf_str(xml, base_link, tip_link).map(|i| i.model)
}

/// Reads a URDF file; see [`import_urdf_str`].
pub fn from_urdf_file(path: impl AsRef<Path>, base_link: Option<&str>, tip_link: Option<&str>) -> Result<Model> {
    import_urdf_file(path, base_link, tip_link).map(|i| i.model)
}

/// Reads a URDF file and returns the model with the import notes.
pub fn import_urdf_file(path: impl AsRef<Path>, base_link: Option<&str>, tip_link: Option<&str>) -> Result<UrdfImport> {
    let path = path.as_ref();
    let xml = std::fs::read_to_string(path).map_err(|e| Error::Urdf(format!("cannot read {}: {e}", path.display())))?;
    import_urdf_str(&xml, base_link, tip_link)
}

/// Reads a URDF document. `base_link` defaults to the root link; `tip_link` to the only leaf below
/// the base (an error lists the leaves when there are several).
pub fn import_urdf_str(xml: &str, base_link: Option<&str>, tip_link: Option<&str>) -> Result<UrdfImport> {
    let mut notes = Vec::new();
    let cleaned = drop_identical_duplicate_origins(xml, &mut notes)?;
    let robot = urdf_rs::read_from_string(&cleaned).map_err(|e| Error::Urdf(format!("malformed URDF: {e}")))?;

    let link_names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    let mut parent_joint: HashMap<&str, usize> = HashMap::new();
    for (i, j) in robot.joints.iter().enumerate() {
        for end in [&j.parent.link, &j.child.link] {
            if !link_names.contains(&end.as_str()) {
                return Err(Error::Urdf(format!("joint '{}' refers to link '{end}', which the file does not define", j.name)));
            }
        }
        if parent_joint.insert(j.child.link.as_str(), i).is_some() {
            return Err(Error::Urdf(format!("link '{}' is the child of more than one joint", j.child.link)));
        }
    }
    let roots: Vec<&str> = link_names.iter().copied().filter(|l| !parent_joint.contains_key(l)).collect();
    let base = match base_link {
        Some(b) => {
            if !link_names.contains(&b) {
                return Err(Error::Urdf(format!("base_link '{b}' is not a link of the file (links: {})", link_names.join(", "))));
            }
            b
        }
        None => match roots.as_slice() {
            [r] => r,
            _ => return Err(Error::Urdf(format!("expected one root link, found {}: {}", roots.len(), roots.join(", ")))),
        },
    };
    let children_of =
        |link: &str| -> Vec<usize> { robot.joints.iter().enumerate().filter(|(_, j)| j.parent.link == link).map(|(i, _)| i).collect() };
    let tip = match tip_link {
        Some(t) => {
            if !link_names.contains(&t) {
                return Err(Error::Urdf(format!("tip_link '{t}' is not a link of the file (links: {})", link_names.join(", "))));
            }
            t
        }
        None => {
            let mut leaves = Vec::new();
            let mut stack = vec![base];
            while let Some(l) = stack.pop() {
                let c = children_of(l);
                if c.is_empty() {
                    leaves.push(l);
                }
                stack.extend(c.iter().map(|&i| robot.joints[i].child.link.as_str()));
            }
            match leaves.as_slice() {
                [t] => *t,
                _ => {
                    leaves.sort_unstable();
                    return Err(Error::Urdf(format!("several leaf links below '{base}', name tip_link: {}", leaves.join(", "))));
                }
            }
        }
    };

    // Path of joints from base to tip.
    let mut path = Vec::new();
    let mut link = tip;
    while link != base {
        let Some(&j) = parent_joint.get(link) else {
            return Err(Error::Urdf(format!("tip_link '{tip}' is not below base_link '{base}'")));
        };
        path.push(j);
        link = robot.joints[j].parent.link.as_str();
    }
    path.reverse();

    // Which moving joint (0-based) carries each path link, and the transform owner-link ← link.
    let mut b = ModelBuilder::new(robot.name.clone());
    let mut owner: HashMap<&str, (Option<usize>, IsometryMatrix3<f64>)> = HashMap::new();
    owner.insert(base, (None, IsometryMatrix3::identity()));
    let mut current = (None, IsometryMatrix3::identity());
    for &ji in &path {
        let j = &robot.joints[ji];
        let origin = pose(&j.origin);
        if j.mimic.is_some() && j.joint_type != urdf_rs::JointType::Fixed {
            return Err(Error::Urdf(format!("joint '{}' on the chain mimics another joint; mimic joints are not supported", j.name)));
        }
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => {
                b = b.fixed(origin);
                current.1 *= origin;
                owner.insert(j.child.link.as_str(), current);
                continue;
            }
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            ref other => {
                return Err(Error::Urdf(format!(
                    "joint '{}' on the chain is {other:?}; only revolute, continuous, prismatic and fixed joints are supported",
                    j.name
                )))
            }
        };
        let continuous = j.joint_type == urdf_rs::JointType::Continuous;
        let limits = read_limits(j, continuous, &mut notes)?;
        let axis = Vector3::from(j.axis.xyz.0);
        b = b.joint(JointSpec { name: j.name.clone(), kind, axis, continuous, limits }, origin, IsometryMatrix3::identity());
        current = (Some(b.dof() - 1), IsometryMatrix3::identity());
        owner.insert(j.child.link.as_str(), current);
    }

    // Links rigidly attached to the path through fixed joints inherit their owner.
    let mut stack: Vec<&str> = owner.keys().copied().collect();
    while let Some(l) = stack.pop() {
        let (own, x) = owner[l];
        for ci in children_of(l) {
            let j = &robot.joints[ci];
            let child = j.child.link.as_str();
            if owner.contains_key(child) {
                continue;
            }
            if j.joint_type == urdf_rs::JointType::Fixed {
                owner.insert(child, (own, x * pose(&j.origin)));
                stack.push(child);
            } else {
                notes.push(format!(
                    "link '{child}' hangs off the chain through {:?} joint '{}': not part of the model",
                    j.joint_type, j.name
                ));
            }
        }
    }

    for l in &robot.links {
        let Some(&(joint, owner_from_link)) = owner.get(l.name.as_str()) else { continue };
        let inertial = &l.inertial;
        if inertial.mass.value == 0.0 {
            continue;
        }
        let i = &inertial.inertia;
        let tensor = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
        let frame = pose(&inertial.origin);
        let r = frame.rotation.matrix();
        let in_link = Inertia::new(inertial.mass.value, frame.translation.vector, r * tensor * r.transpose());
        b = b.body(Body {
            name: l.name.clone(),
            joint,
            inertia: in_link.expressed_in(&owner_from_link),
            volume: 0.0,
            center_of_buoyancy: (owner_from_link * nalgebra::Point3::from(frame.translation.vector)).coords,
            hydrodynamics: None,
        });
    }
    let model = b.build().map_err(|e| match e {
        Error::InvalidModel { what, reason } => Error::Urdf(format!("{what}: {reason}")),
        other => other,
    })?;
    Ok(UrdfImport { model, notes })
}

/// URDF pose: `Trans(xyz) · Rz(yaw) · Ry(pitch) · Rx(roll)`.
fn pose(p: &urdf_rs::Pose) -> IsometryMatrix3<f64> {
    let [x, y, z] = p.xyz.0;
    let [roll, pitch, yaw] = p.rpy.0;
    IsometryMatrix3::from_parts(Translation3::new(x, y, z), Rotation3::from_euler_angles(roll, pitch, yaw))
}

fn read_limits(j: &urdf_rs::Joint, continuous: bool, notes: &mut Vec<String>) -> Result<JointLimits> {
    let l = &j.limit;
    let mut unset = |value: f64, what: &str| -> Result<f64> {
        if value.is_nan() || value < 0.0 {
            return Err(Error::Urdf(format!("joint '{}': {what} limit must be >= 0, got {value}", j.name)));
        }
        if value == 0.0 {
            notes.push(format!("joint '{}': {what}=\"0\" read as no {what} limit", j.name));
            return Ok(f64::INFINITY);
        }
        Ok(value)
    };
    let velocity = unset(l.velocity, "velocity")?;
    let effort = unset(l.effort, "effort")?;
    let (lower, upper) = if continuous { (f64::NEG_INFINITY, f64::INFINITY) } else { (l.lower, l.upper) };
    if !(lower <= upper) {
        return Err(Error::Urdf(format!("joint '{}': lower limit {lower} is above upper limit {upper}", j.name)));
    }
    Ok(JointLimits { lower, upper, velocity, effort })
}

/// Removes repeated identical `<origin>` children of any element (recording a note); errors on
/// repeated origins that differ, since which one a reader would take is not defined by URDF.
fn drop_identical_duplicate_origins(xml: &str, notes: &mut Vec<String>) -> Result<String> {
    let mut root: xml::Element = xml.parse().map_err(|e| Error::Urdf(format!("malformed XML: {e}")))?;
    fn walk(e: &mut xml::Element, notes: &mut Vec<String>) -> Result<()> {
        let mut first: Option<HashMap<(String, Option<String>), String>> = None;
        let mut problem = None;
        let owner = format!("<{} name=\"{}\">", e.name, e.get_attribute("name", None).unwrap_or(""));
        e.children.retain(|c| {
            let xml::Xml::ElementNode(c) = c else { return true };
            if c.name != "origin" {
                return true;
            }
            match &first {
                None => {
                    first = Some(c.attributes.clone());
                    true
                }
                Some(a) if *a == c.attributes => {
                    notes.push(format!("{owner}: repeated identical <origin> dropped"));
                    false
                }
                Some(_) => {
                    problem = Some(format!("{owner} has several <origin> elements that differ"));
                    true
                }
            }
        });
        if let Some(p) = problem {
            return Err(Error::Urdf(p));
        }
        for c in &mut e.children {
            if let xml::Xml::ElementNode(c) = c {
                walk(c, notes)?;
            }
        }
        Ok(())
    }
    walk(&mut root, notes)?;
    Ok(format!("{root}"))
}
