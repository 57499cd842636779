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
//!
//! # Untrusted input
//! A URDF may come from anywhere, so the reader refuses, with an [`Error::Urdf`] that names what is
//! wrong, everything it cannot read without guessing, and it never lets a document make it recurse,
//! allocate or loop without bound:
//!
//! - **Before any XML parser runs**, one linear pass over the text (a transcription of RustyXML's
//!   tokenizer, counting what it would open and close) refuses documents larger than
//!   [`MAX_DOCUMENT_BYTES`], nested deeper than [`MAX_DEPTH`], with more than [`MAX_ELEMENTS`]
//!   elements, or with anything but one root element. The parsers below recurse once per level
//!   (RustyXML's printer and tree drop, serde-xml-rs's deserialiser) and RustyXML's namespace lookup
//!   costs time quadratic in the depth: 20 000 levels overflow any default stack.
//! - The parsed tree is checked before urdf-rs reads it: element and attribute names are plain XML
//!   names without namespaces (an unexpanded xacro file is refused as such); the root is `<robot>`
//!   with a name and a URDF version 1.0, 1.1 or 1.2; at most [`MAX_LINKS`] links and [`MAX_JOINTS`]
//!   joints; every link and joint has a non-empty name of at most [`MAX_NAME_BYTES`] bytes, unique
//!   among the links (or joints); every joint has a known `type`, exactly one `<parent link>` and one
//!   `<child link>` naming links of the file, at most one of each other element, a `<limit>` when it
//!   is revolute or prismatic (with `effort` and `velocity` before URDF 1.2), an `<axis>` with `xyz`;
//!   every `<inertial>` one `<mass value>` and one `<inertia>` with its six entries. Every number the
//!   model is built from (origins `xyz`, `rpy`, `quat_xyzw`; axes; limits; masses; inertias) must be
//!   the right count of finite numbers of magnitude at most [`MAX_MAGNITUDE`] (SI units): `nan`,
//!   `inf`, `1e308` and words are errors, not dropped or clamped.
//! - The joints must form a forest: no joint whose parent is its child, no link that is the child
//!   of two joints, no cycle. Every walk over the tree is then bounded by the number of links.
//! - The chain between base and tip may hold at most [`MAX_DOF`] moving joints,
//!   checked before the model is built.
//! - What urdf-rs reads is re-written from the checked tree: only the elements the model is built
//!   from (links, inertials, joints with their origin, ends, axis, limit and mimic; not visuals,
//!   collisions, materials or extensions, which are not read), their plain attributes (no namespace
//!   declarations or namespaced attributes), every value escaped; what it returns is checked
//!   against the tree.

use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Vector3};

use super::{Body, CollisionGeometry, CollisionObject, Frame, Inertia, JointKind, JointLimits, JointSpec, Model, ModelBuilder, MAX_DOF};
use crate::collision::Shape;
use crate::error::{Error, Result};

/// The largest document read, bytes (16 MiB; the manufacturer's files are about 15 kB).
pub const MAX_DOCUMENT_BYTES: usize = 16 << 20;

/// The deepest element nesting read. A URDF needs 5 levels (`robot/link/visual/geometry/mesh`);
/// the XML parsers underneath recurse once per level and, built with the dependencies unoptimised
/// (the worst case), overflow a 2 MiB thread stack at about 1 250 levels (8 MiB: 5 000), optimised at
/// about 3 800 (8 MiB: 15 000): 64 keeps a margin of 19 or more on a test thread.
pub const MAX_DEPTH: usize = 64;

/// The most XML elements read (every link with a visual, a collision and an inertial is about 10).
pub const MAX_ELEMENTS: usize = 250_000;

/// The most `<link>` elements read.
pub const MAX_LINKS: usize = 10_000;

/// The most `<joint>` elements read.
pub const MAX_JOINTS: usize = 10_000;

/// The longest link, joint or robot name, bytes.
pub const MAX_NAME_BYTES: usize = 1024;

/// The largest magnitude of any number the model is built from, in SI units (m, rad, kg, kg·m², N·m,
/// N, rad/s, m/s). Anything larger is taken for corrupt data; the exporter writes absent position
/// limits as ±1e9.
pub const MAX_MAGNITUDE: f64 = 1e9;

/// The longest run of `]` read inside a CDATA section (the parser counts them in a byte).
const MAX_CDATA_BRACKETS: u8 = 250;

/// How many names an error message lists before it only gives the count.
const LISTED_NAMES: usize = 20;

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

/// Reads a URDF file and returns the model with the import notes. Files larger than
/// [`MAX_DOCUMENT_BYTES`] are refused before they are read.
pub fn import_urdf_file(path: impl AsRef<Path>, base_link: Option<&str>, tip_link: Option<&str>) -> Result<UrdfImport> {
    let path = path.as_ref();
    let cannot_read = |e: std::io::Error| Error::Urdf(format!("cannot read {}: {e}", path.display()));
    let file = std::fs::File::open(path).map_err(cannot_read)?;
    if let Ok(meta) = file.metadata() {
        if meta.len() > MAX_DOCUMENT_BYTES as u64 {
            return Err(too_large(&format!("{} is {} bytes", path.display(), meta.len())));
        }
    }
    // Bounded even where the size is unknown (pipes, special files).
    let mut bytes = Vec::new();
    file.take(MAX_DOCUMENT_BYTES as u64 + 1).read_to_end(&mut bytes).map_err(cannot_read)?;
    if bytes.len() > MAX_DOCUMENT_BYTES {
        return Err(too_large(&format!("{} has more than {MAX_DOCUMENT_BYTES} bytes", path.display())));
    }
    let xml = String::from_utf8(bytes).map_err(|e| Error::Urdf(format!("cannot read {}: not UTF-8 text ({e})", path.display())))?;
    import_urdf_str(&xml, base_link, tip_link)
}

fn too_large(what: &str) -> Error {
    Error::Urdf(format!("document too large: {what}, at most {MAX_DOCUMENT_BYTES} bytes (MAX_DOCUMENT_BYTES) are read"))
}

/// Reads a URDF document. `base_link` defaults to the root link; `tip_link` to the only leaf below
/// the base (an error lists the leaves when there are several). See the module docs for what is
/// refused.
pub fn import_urdf_str(xml: &str, base_link: Option<&str>, tip_link: Option<&str>) -> Result<UrdfImport> {
    check_text(xml)?;
    let mut root: xml::Element = xml.parse().map_err(|e| Error::Urdf(format!("malformed XML: {e}")))?;
    check_xml_names(&root)?;
    let mut notes = Vec::new();
    drop_identical_duplicate_origins(&mut root, &mut notes)?;
    let skeleton = check_urdf_tree(&root)?;
    let tree = Tree::new(&skeleton)?;
    let mut cleaned = String::with_capacity(xml.len());
    write_kinematic_urdf(&root, &mut cleaned);
    drop(root);
    let robot = urdf_rs::read_from_string(&cleaned).map_err(|e| Error::Urdf(format!("malformed URDF: {e}")))?;
    drop(cleaned);
    skeleton.check_matches(&robot)?;

    let link_names = &skeleton.links;
    let find_link = |name: &str, what: &str| -> Result<usize> {
        tree.link_index.get(name).copied().ok_or_else(|| {
            Error::Urdf(format!(
                "{what} '{}' is not a link of the file (links: {})",
                short(name),
                listed(link_names.iter().map(String::as_str))
            ))
        })
    };
    let base = match base_link {
        Some(b) => find_link(b, "base_link")?,
        None => {
            let roots: Vec<usize> = (0..link_names.len()).filter(|&l| tree.parent_joint[l].is_none()).collect();
            match roots.as_slice() {
                [r] => *r,
                _ => {
                    return Err(Error::Urdf(format!(
                        "expected one root link, found {}: {}",
                        roots.len(),
                        listed(roots.iter().map(|&r| link_names[r].as_str()))
                    )))
                }
            }
        }
    };
    let tip = match tip_link {
        Some(t) => find_link(t, "tip_link")?,
        None => {
            // The links form a forest (checked above): the walk visits each link below base once.
            let mut leaves = Vec::new();
            let mut stack = vec![base];
            while let Some(l) = stack.pop() {
                let children = &tree.children[l];
                if children.is_empty() {
                    leaves.push(l);
                }
                stack.extend(children.iter().map(|&j| tree.joint_child[j]));
            }
            match leaves.as_slice() {
                [leaf] => *leaf,
                _ => {
                    let mut leaves: Vec<&str> = leaves.iter().map(|&l| link_names[l].as_str()).collect();
                    leaves.sort_unstable();
                    return Err(Error::Urdf(format!(
                        "several leaf links below '{}', name tip_link: {}",
                        short(&link_names[base]),
                        listed(leaves.iter().copied())
                    )));
                }
            }
        }
    };

    // Path of joints from base to tip: at most one step per joint (the tree has no cycle).
    let mut path = Vec::new();
    let mut link = tip;
    while link != base {
        let Some(j) = tree.parent_joint[link] else {
            return Err(Error::Urdf(format!(
                "tip_link '{}' is not below base_link '{}'",
                short(&link_names[tip]),
                short(&link_names[base])
            )));
        };
        path.push(j);
        link = tree.joint_parent[j];
        if path.len() > robot.joints.len() {
            return Err(Error::Urdf("internal error: the path from tip to base is longer than the number of joints".into()));
        }
    }
    path.reverse();
    let moving = path.iter().filter(|&&j| robot.joints[j].joint_type != urdf_rs::JointType::Fixed).count();
    if moving > MAX_DOF {
        return Err(Error::Urdf(format!(
            "the chain from '{}' to '{}' has {moving} moving joints; a model has at most {MAX_DOF} (MAX_DOF)",
            short(&link_names[base]),
            short(&link_names[tip])
        )));
    }

    // Which moving joint (0-based) carries each path link, and the transform owner-link ← link.
    let mut b = ModelBuilder::new(robot.name.clone());
    let mut owner: Vec<Option<(Option<usize>, IsometryMatrix3<f64>)>> = vec![None; link_names.len()];
    owner[base] = Some((None, IsometryMatrix3::identity()));
    let mut current = (None, IsometryMatrix3::identity());
    let mut moving_joints = 0;
    for &ji in &path {
        let j = &robot.joints[ji];
        let origin = pose(&j.origin);
        if j.mimic.is_some() && j.joint_type != urdf_rs::JointType::Fixed {
            return Err(Error::Urdf(format!(
                "joint '{}' on the chain mimics another joint; mimic joints are not supported",
                short(&j.name)
            )));
        }
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => {
                b = b.fixed(origin);
                current.1 *= origin;
                owner[tree.joint_child[ji]] = Some(current);
                continue;
            }
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            ref other => {
                return Err(Error::Urdf(format!(
                    "joint '{}' on the chain is {other:?}; only revolute, continuous, prismatic and fixed joints are supported",
                    short(&j.name)
                )))
            }
        };
        let continuous = j.joint_type == urdf_rs::JointType::Continuous;
        let limits = read_limits(j, continuous, skeleton.joints[ji].has_limit, &mut notes)?;
        let axis = Vector3::from(j.axis.xyz.0);
        // The builder's own threshold; checked here so that every joint given to it is kept.
        if !(axis.norm() > 1e-12) {
            return Err(Error::Urdf(format!(
                "joint '{}': <axis xyz=\"{} {} {}\"> must be a non-zero vector",
                short(&j.name),
                axis.x,
                axis.y,
                axis.z
            )));
        }
        b = b.joint(JointSpec { name: j.name.clone(), kind, axis, continuous, limits }, origin, IsometryMatrix3::identity());
        current = (Some(moving_joints), IsometryMatrix3::identity());
        moving_joints += 1;
        owner[tree.joint_child[ji]] = Some(current);
    }

    // Links rigidly attached to the path through fixed joints inherit their owner (each link is
    // pushed at most once: it gets an owner when pushed).
    let mut stack: Vec<usize> = (0..link_names.len()).filter(|&l| owner[l].is_some()).collect();
    while let Some(l) = stack.pop() {
        let Some((own, x)) = owner[l] else { continue };
        for &ci in &tree.children[l] {
            let j = &robot.joints[ci];
            let child = tree.joint_child[ci];
            if owner[child].is_some() {
                continue;
            }
            if j.joint_type == urdf_rs::JointType::Fixed {
                owner[child] = Some((own, x * pose(&j.origin)));
                stack.push(child);
            } else {
                notes.push(format!(
                    "link '{}' hangs off the chain through {:?} joint '{}': not part of the model",
                    short(&link_names[child]),
                    j.joint_type,
                    short(&j.name)
                ));
            }
        }
    }

    for (li, l) in robot.links.iter().enumerate() {
        let Some((joint, owner_from_link)) = owner[li] else { continue };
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
    let as_urdf_error = |e| match e {
        Error::InvalidModel { what, reason } => Error::Urdf(format!("{what}: {reason}")),
        other => other,
    };
    let model = b.build().map_err(as_urdf_error)?;
    let geometry = read_collisions(&robot, &owner, model.dof(), &mut notes)?;
    let model = model.with_collision_geometry(geometry).map_err(as_urdf_error)?;
    Ok(UrdfImport { model, notes })
}

/// The `<collision>` primitives of every link on the model (`owner`: the moving joint that carries
/// the link, or the base, and `owner link ← link`) as collision objects on the model's frames, with
/// the same-and-adjacent rule's allowed pairs; meshes, capsules and the collisions of links off the
/// chain are listed in `notes`.
fn read_collisions(
    robot: &urdf_rs::Robot,
    owner: &[Option<(Option<usize>, IsometryMatrix3<f64>)>],
    dof: usize,
    notes: &mut Vec<String>,
) -> Result<CollisionGeometry> {
    let mut geometry = CollisionGeometry::new(dof);
    for (li, l) in robot.links.iter().enumerate() {
        if l.collision.is_empty() {
            continue;
        }
        let Some((joint, owner_from_link)) = owner[li] else {
            notes.push(format!(
                "link '{}' is not part of the chain: its {} <collision> element(s) are not read",
                short(&l.name),
                l.collision.len()
            ));
            continue;
        };
        for (k, c) in l.collision.iter().enumerate() {
            let what = format!("link '{}' <collision> #{}", short(&l.name), k + 1);
            let shape = match &c.geometry {
                urdf_rs::Geometry::Sphere { radius } => Shape::sphere(*radius),
                urdf_rs::Geometry::Cylinder { radius, length } => Shape::cylinder(*radius, *length),
                urdf_rs::Geometry::Box { size } => Shape::cuboid(size.0),
                urdf_rs::Geometry::Mesh { filename, .. } => {
                    notes.push(format!("{what} is the mesh '{}': not read (bravo7 has no mesh shape)", short(filename)));
                    continue;
                }
                urdf_rs::Geometry::Capsule { .. } => {
                    notes.push(format!("{what} is a <capsule>, which is no URDF 1.x primitive (readers differ on its length): not read"));
                    continue;
                }
            }
            .map_err(|e| Error::Urdf(format!("{what}: {e}")))?;
            let default_name = format!("{}/{k}", l.name);
            let given = c.name.as_deref().filter(|n| !n.trim().is_empty());
            let mut name = given.unwrap_or(&default_name).to_string();
            while geometry.index_of(&name).is_some() {
                name.push('_');
            }
            if given.is_some_and(|g| g != name) {
                notes.push(format!("{what}: its name '{}' is taken, read as '{}'", short(given.unwrap_or("")), short(&name)));
            }
            let frame = match joint {
                Some(i) => Frame::Link(i),
                None => Frame::Base,
            };
            let placement = owner_from_link * pose(&c.origin);
            geometry.add(CollisionObject { name, frame, placement, shape }).map_err(|e| Error::Urdf(format!("{what}: {e}")))?;
        }
    }
    geometry.allow_same_and_adjacent_frames();
    Ok(geometry)
}

/// URDF pose: `Trans(xyz) · Rz(yaw) · Ry(pitch) · Rx(roll)`.
fn pose(p: &urdf_rs::Pose) -> IsometryMatrix3<f64> {
    let [x, y, z] = p.xyz.0;
    let [roll, pitch, yaw] = p.rpy.0;
    IsometryMatrix3::from_parts(Translation3::new(x, y, z), Rotation3::from_euler_angles(roll, pitch, yaw))
}

fn read_limits(j: &urdf_rs::Joint, continuous: bool, has_limit: bool, notes: &mut Vec<String>) -> Result<JointLimits> {
    if !has_limit {
        // Only continuous joints get here without a <limit> (checked with the tree).
        notes.push(format!("joint '{}' has no <limit>: no velocity or effort limit", short(&j.name)));
        return Ok(JointLimits::NONE);
    }
    let l = &j.limit;
    let mut unset = |value: f64, what: &str| -> Result<f64> {
        if value.is_nan() || value < 0.0 {
            return Err(Error::Urdf(format!("joint '{}': {what} limit must be >= 0, got {value}", short(&j.name))));
        }
        if value == 0.0 {
            notes.push(format!("joint '{}': {what}=\"0\" read as no {what} limit", short(&j.name)));
            return Ok(f64::INFINITY);
        }
        Ok(value)
    };
    let velocity = unset(l.velocity, "velocity")?;
    let effort = unset(l.effort, "effort")?;
    let (lower, upper) = if continuous { (f64::NEG_INFINITY, f64::INFINITY) } else { (l.lower, l.upper) };
    if !(lower <= upper) {
        return Err(Error::Urdf(format!("joint '{}': lower limit {lower} is above upper limit {upper}", short(&j.name))));
    }
    Ok(JointLimits { lower, upper, velocity, effort })
}

// Messages

/// A user-given string for a message: at most 64 characters.
fn short(s: &str) -> String {
    const KEEP: usize = 64;
    match s.char_indices().nth(KEEP) {
        None => s.to_string(),
        Some((cut, _)) => format!("{}… ({} bytes)", &s[..cut], s.len()),
    }
}

/// Names for a message: the first [`LISTED_NAMES`], then the count.
fn listed<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let mut out = String::new();
    let mut count = 0;
    for n in names {
        if count < LISTED_NAMES {
            if count > 0 {
                out.push_str(", ");
            }
            out.push_str(&short(n));
        }
        count += 1;
    }
    if count > LISTED_NAMES {
        out.push_str(&format!(", … ({count} in all)"));
    }
    out
}

mod rewrite;
mod scan;
mod tree;

pub(crate) use rewrite::write_escaped;
use rewrite::write_kinematic_urdf;
use scan::check_text;
use tree::{check_urdf_tree, check_xml_names, drop_identical_duplicate_origins, Tree};
