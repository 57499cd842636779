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
//! - The chain between base and tip may hold at most [`MAX_DOF`](super::MAX_DOF) moving joints,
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

use super::{Body, Inertia, JointKind, JointLimits, JointSpec, Model, ModelBuilder, MAX_DOF};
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

// ---------------------------------------------------------------------------------------------------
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

// ---------------------------------------------------------------------------------------------------
// Pass 1: the raw text, before any parser.

/// Refuses documents too large, too deep, with too many elements or not one root element, by
/// following RustyXML's tokenizer state for state (`xml::Parser`, RustyXML 0.3) and counting the
/// elements it would open and close. Where that tokenizer would stop with an error the scan goes on
/// from outside any tag, counting only: it can then find more (never fewer) elements and levels than
/// the parser reaches.
fn check_text(xml: &str) -> Result<()> {
    if xml.len() > MAX_DOCUMENT_BYTES {
        return Err(too_large(&format!("{} bytes", xml.len())));
    }
    #[derive(Clone, Copy, PartialEq)]
    enum S {
        Outside,
        TagOpened,
        Pi { question: bool },
        TagName,
        CloseTagName,
        InTag,
        AttrName { space: bool },
        ExpectDelimiter,
        AttrValue(char),
        ExpectClose,
        ExpectSpaceOrClose,
        Exclamation,
        CdataOpening(u8),
        Cdata(u8),
        CommentOpening,
        Comment(u8),
        CommentEnd,
        Doctype(u8),
    }
    enum Ev {
        Nothing,
        Start,
        End,
        Fail,
    }
    let (mut depth, mut elements, mut roots, mut line) = (0usize, 0usize, 0usize, 1usize);
    let mut failed = false;
    let mut st = S::Outside;
    for c in xml.chars() {
        if c == '\n' {
            line += 1;
        }
        let ws = matches!(c, ' ' | '\t' | '\r' | '\n');
        let (next, ev) = match st {
            S::Outside => match c {
                '<' => (S::TagOpened, Ev::Nothing),
                _ if depth == 0 && !ws && c != '\u{feff}' && !failed => {
                    return Err(Error::Urdf(format!("malformed XML: text outside the root element at line {line}")))
                }
                _ => (S::Outside, Ev::Nothing),
            },
            S::TagOpened => match c {
                '?' => (S::Pi { question: false }, Ev::Nothing),
                '!' => (S::Exclamation, Ev::Nothing),
                '/' => (S::CloseTagName, Ev::Nothing),
                _ => (S::TagName, Ev::Nothing),
            },
            S::Pi { question } => match c {
                '?' => (S::Pi { question: true }, Ev::Nothing),
                '>' if question => (S::Outside, Ev::Nothing),
                _ => (st, Ev::Nothing),
            },
            S::TagName => match c {
                '/' => (S::ExpectClose, Ev::Start),
                '>' => (S::Outside, Ev::Start),
                _ if ws => (S::InTag, Ev::Nothing),
                _ => (st, Ev::Nothing),
            },
            S::CloseTagName => match c {
                '>' => (S::Outside, Ev::End),
                _ if ws => (S::ExpectSpaceOrClose, Ev::End),
                _ => (st, Ev::Nothing),
            },
            S::InTag => match c {
                '/' => (S::ExpectClose, Ev::Start),
                '>' => (S::Outside, Ev::Start),
                _ if ws => (st, Ev::Nothing),
                _ => (S::AttrName { space: false }, Ev::Nothing),
            },
            S::AttrName { space } => match c {
                '=' => (S::ExpectDelimiter, Ev::Nothing),
                _ if ws => (S::AttrName { space: true }, Ev::Nothing),
                _ if !space => (st, Ev::Nothing),
                _ => (S::Outside, Ev::Fail),
            },
            S::ExpectDelimiter => match c {
                '"' | '\'' => (S::AttrValue(c), Ev::Nothing),
                _ if ws => (st, Ev::Nothing),
                _ => (S::Outside, Ev::Fail),
            },
            S::AttrValue(delimiter) => (if c == delimiter { S::InTag } else { st }, Ev::Nothing),
            S::ExpectClose => match c {
                '>' => (S::Outside, Ev::End),
                _ => (S::Outside, Ev::Fail),
            },
            S::ExpectSpaceOrClose => match c {
                '>' => (S::Outside, Ev::Nothing),
                _ if ws => (st, Ev::Nothing),
                _ => (S::Outside, Ev::Fail),
            },
            S::Exclamation => match c {
                '-' => (S::CommentOpening, Ev::Nothing),
                '[' => (S::CdataOpening(0), Ev::Nothing),
                'D' => (S::Doctype(0), Ev::Nothing),
                _ => (S::Outside, Ev::Fail),
            },
            S::CdataOpening(k) => match (c, k) {
                ('[', 5) => (S::Cdata(0), Ev::Nothing),
                (_, _) if k < 5 && c == ['C', 'D', 'A', 'T', 'A'][k as usize] => (S::CdataOpening(k + 1), Ev::Nothing),
                _ => (S::Outside, Ev::Fail),
            },
            S::Cdata(brackets) => match c {
                // RustyXML counts a run of ']' in a u8 (and overflows at 256).
                ']' if brackets >= MAX_CDATA_BRACKETS => {
                    return Err(Error::Urdf(format!(
                        "malformed XML: more than {MAX_CDATA_BRACKETS} ']' in a row inside CDATA at line {line}"
                    )))
                }
                ']' => (S::Cdata(brackets + 1), Ev::Nothing),
                '>' if brackets >= 2 => (S::Outside, Ev::Nothing),
                _ => (S::Cdata(0), Ev::Nothing),
            },
            S::CommentOpening => match c {
                '-' => (S::Comment(0), Ev::Nothing),
                _ => (S::Outside, Ev::Fail),
            },
            S::Comment(dashes) => match c {
                '-' if dashes == 1 => (S::CommentEnd, Ev::Nothing),
                '-' => (S::Comment(1), Ev::Nothing),
                _ => (S::Comment(0), Ev::Nothing),
            },
            S::CommentEnd => match c {
                '>' => (S::Outside, Ev::Nothing),
                _ => (S::Outside, Ev::Fail),
            },
            S::Doctype(k) => match k {
                0..=5 if c == ['O', 'C', 'T', 'Y', 'P', 'E'][k as usize] => (S::Doctype(k + 1), Ev::Nothing),
                0..=5 => (S::Outside, Ev::Fail),
                6 if ws => (S::Doctype(7), Ev::Nothing),
                6 => (S::Outside, Ev::Fail),
                _ if c == '>' => (S::Outside, Ev::Nothing),
                _ => (st, Ev::Nothing),
            },
        };
        st = next;
        match ev {
            Ev::Nothing => {}
            Ev::Fail => failed = true,
            Ev::Start => {
                if depth == 0 {
                    roots += 1;
                    if roots > 1 && !failed {
                        return Err(Error::Urdf(format!(
                            "malformed XML: a second top-level element at line {line}; a URDF document has one <robot> element"
                        )));
                    }
                }
                depth += 1;
                elements += 1;
                if depth > MAX_DEPTH {
                    return Err(Error::Urdf(format!(
                        "elements nested more than {MAX_DEPTH} deep (MAX_DEPTH) at line {line}; a URDF needs about 5 levels"
                    )));
                }
                if elements > MAX_ELEMENTS {
                    return Err(Error::Urdf(format!("more than {MAX_ELEMENTS} XML elements (MAX_ELEMENTS) by line {line}")));
                }
            }
            Ev::End => depth = depth.saturating_sub(1),
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------------
// Pass 2: the parsed tree (at most MAX_DEPTH deep: recursion over it is bounded).

fn child_elements(e: &xml::Element) -> impl Iterator<Item = &xml::Element> {
    e.children.iter().filter_map(|c| match c {
        xml::Xml::ElementNode(c) => Some(c),
        _ => None,
    })
}

/// An XML name without a namespace prefix, as every URDF name is: a letter or `_`, then letters,
/// digits, `_`, `-`, `.`. (RustyXML accepts `<`, `=`, quotes and more in names, which another parser
/// would split differently.)
fn is_plain_xml_name(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some(c) if c.is_alphabetic() || c == '_') && chars.all(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

fn check_xml_names(e: &xml::Element) -> Result<()> {
    if !is_plain_xml_name(&e.name) {
        return Err(Error::Urdf(format!("malformed XML: <{}> is not a valid element name", short(&e.name))));
    }
    if let Some(ns) = &e.ns {
        return Err(Error::Urdf(format!(
            "element <{}> is in the XML namespace '{}'; URDF elements have none (is this an unexpanded xacro file?)",
            short(&e.name),
            short(ns)
        )));
    }
    for (name, ns) in e.attributes.keys() {
        if ns.is_none() && !is_plain_xml_name(name) {
            return Err(Error::Urdf(format!("malformed XML: <{} {}=...> is not a valid attribute name", short(&e.name), short(name))));
        }
    }
    child_elements(e).try_for_each(check_xml_names)
}

/// Removes repeated identical `<origin>` children of any element (recording a note); errors on
/// repeated origins that differ, since which one a reader would take is not defined by URDF.
fn drop_identical_duplicate_origins(root: &mut xml::Element, notes: &mut Vec<String>) -> Result<()> {
    fn walk(e: &mut xml::Element, notes: &mut Vec<String>) -> Result<()> {
        let mut first: Option<HashMap<(String, Option<String>), String>> = None;
        let mut problem = None;
        let owner = format!("<{} name=\"{}\">", e.name, short(e.get_attribute("name", None).unwrap_or("")));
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
    walk(root, notes)
}

/// What the checked tree says about the links and joints, to check urdf-rs's reading against.
struct Skeleton {
    name: String,
    links: Vec<String>,
    joints: Vec<JointSkeleton>,
}

struct JointSkeleton {
    name: String,
    kind: urdf_rs::JointType,
    parent: String,
    child: String,
    has_limit: bool,
}

impl Skeleton {
    /// urdf-rs (serde) also takes child elements for attributes: a `<name>` element could shadow
    /// the checked `name` attribute. Such a document is refused.
    fn check_matches(&self, robot: &urdf_rs::Robot) -> Result<()> {
        let shadowed = |what: &str| Err(Error::Urdf(format!("malformed URDF: child elements of {what} shadow its attributes")));
        if robot.name != self.name {
            return shadowed("<robot>");
        }
        if robot.links.len() != self.links.len() || robot.joints.len() != self.joints.len() {
            return shadowed("<robot>");
        }
        for (l, s) in robot.links.iter().zip(&self.links) {
            if l.name != *s {
                return shadowed(&format!("<link name=\"{}\">", short(s)));
            }
        }
        for (j, s) in robot.joints.iter().zip(&self.joints) {
            if j.name != s.name || j.joint_type != s.kind || j.parent.link != s.parent || j.child.link != s.child {
                return shadowed(&format!("<joint name=\"{}\">", short(&s.name)));
            }
        }
        Ok(())
    }
}

#[derive(Clone, Copy, PartialEq, PartialOrd)]
struct Version(u32, u32);

fn check_name(what: &str, value: Option<&str>, attribute: &str) -> Result<String> {
    let Some(v) = value else {
        return Err(Error::Urdf(format!("{what} has no {attribute} attribute")));
    };
    if v.trim().is_empty() {
        return Err(Error::Urdf(format!("{what} has an empty {attribute}")));
    }
    if v.len() > MAX_NAME_BYTES {
        return Err(Error::Urdf(format!(
            "{what}: {attribute} '{}' is {} bytes long; at most {MAX_NAME_BYTES} (MAX_NAME_BYTES) are read",
            short(v),
            v.len()
        )));
    }
    Ok(v.to_string())
}

/// The child of `e` named `name`, if any; more than one is an error.
fn single<'a>(what: &str, e: &'a xml::Element, name: &str) -> Result<Option<&'a xml::Element>> {
    at_most_one(what, e, name, "at most one")
}

fn at_most_one<'a>(what: &str, e: &'a xml::Element, name: &str, expected: &str) -> Result<Option<&'a xml::Element>> {
    let mut found = child_elements(e).filter(|c| c.name == name);
    let first = found.next();
    let more = found.count();
    if more > 0 {
        return Err(Error::Urdf(format!("{what} has {} <{name}> elements, expected {expected}", more + 1)));
    }
    Ok(first)
}

/// The one child of `e` named `name`.
fn required<'a>(what: &str, e: &'a xml::Element, name: &str) -> Result<&'a xml::Element> {
    at_most_one(what, e, name, "one")?.ok_or_else(|| Error::Urdf(format!("{what} has no <{name}> element")))
}

/// Checks that attribute `attribute` of `e`, if present (`required`: it must be), holds exactly
/// `count` finite numbers of magnitude at most [`MAX_MAGNITUDE`].
fn check_numbers(what: &str, e: &xml::Element, attribute: &str, count: usize, required: bool) -> Result<Option<Vec<f64>>> {
    let Some(text) = e.get_attribute(attribute, None) else {
        if required {
            return Err(Error::Urdf(format!("{what} <{}> has no {attribute} attribute", e.name)));
        }
        return Ok(None);
    };
    let bad = |problem: String| Err(Error::Urdf(format!("{what} <{} {attribute}=\"{}\">: {problem}", e.name, short(text))));
    let mut values = Vec::with_capacity(count);
    for token in text.split_whitespace() {
        let Ok(v) = token.parse::<f64>() else {
            return bad(format!("'{}' is not a number", short(token)));
        };
        if !v.is_finite() {
            return bad(format!("{} is not a finite number", short(token)));
        }
        if v.abs() > MAX_MAGNITUDE {
            return bad(format!("{} is out of range: every number must be within ±{MAX_MAGNITUDE:e} (MAX_MAGNITUDE)", short(token)));
        }
        values.push(v);
        if values.len() > count {
            break;
        }
    }
    if values.len() != count {
        let got = if values.len() > count { "more".to_string() } else { values.len().to_string() };
        return bad(format!("expected {count} number{}, got {got}", if count == 1 { "" } else { "s" }));
    }
    Ok(Some(values))
}

fn check_origin(what: &str, owner: &xml::Element, version: Version) -> Result<()> {
    let Some(o) = single(what, owner, "origin")? else { return Ok(()) };
    check_numbers(what, o, "xyz", 3, false)?;
    check_numbers(what, o, "rpy", 3, false)?;
    if let Some(q) = check_numbers(what, o, "quat_xyzw", 4, false)? {
        if version < Version(1, 1) {
            return Err(Error::Urdf(format!(
                "{what} <origin quat_xyzw>: quaternions need <robot version=\"1.1\"> or later (URDF 1.0 readers ignore them)"
            )));
        }
        if q.iter().all(|&v| v == 0.0) {
            return Err(Error::Urdf(format!("{what} <origin quat_xyzw=\"0 0 0 0\">: the quaternion must be non-zero")));
        }
    }
    Ok(())
}

const JOINT_TYPES: [(&str, urdf_rs::JointType); 7] = [
    ("revolute", urdf_rs::JointType::Revolute),
    ("continuous", urdf_rs::JointType::Continuous),
    ("prismatic", urdf_rs::JointType::Prismatic),
    ("fixed", urdf_rs::JointType::Fixed),
    ("floating", urdf_rs::JointType::Floating),
    ("planar", urdf_rs::JointType::Planar),
    ("spherical", urdf_rs::JointType::Spherical),
];

/// Checks the `<robot>`, its links and joints (names, required elements and attributes, numbers)
/// and returns their skeleton.
fn check_urdf_tree(root: &xml::Element) -> Result<Skeleton> {
    if root.name != "robot" {
        return Err(Error::Urdf(format!("the root element is <{}>, expected <robot>", short(&root.name))));
    }
    let name = check_name("<robot>", root.get_attribute("name", None), "name")?;
    let version = match root.get_attribute("version", None) {
        None => Version(1, 0),
        Some(v) => {
            let parsed = v.trim().split_once('.').and_then(|(a, b)| Some(Version(a.parse().ok()?, b.parse().ok()?)));
            match parsed {
                Some(p) if [Version(1, 0), Version(1, 1), Version(1, 2)].contains(&p) => p,
                _ => return Err(Error::Urdf(format!("<robot version=\"{}\">: expected URDF version 1.0, 1.1 or 1.2", short(v)))),
            }
        }
    };
    let (n_links, n_joints) = child_elements(root).fold((0, 0), |(l, j), c| match c.name.as_str() {
        "link" => (l + 1, j),
        "joint" => (l, j + 1),
        _ => (l, j),
    });
    if n_links > MAX_LINKS || n_joints > MAX_JOINTS {
        return Err(Error::Urdf(format!(
            "the file has {n_links} links and {n_joints} joints; at most {MAX_LINKS} links (MAX_LINKS) and {MAX_JOINTS} joints (MAX_JOINTS) are read"
        )));
    }
    let mut links = Vec::with_capacity(n_links);
    let mut joints = Vec::with_capacity(n_joints);
    for e in child_elements(root) {
        match e.name.as_str() {
            "link" => {
                let name = check_name(&format!("<link> #{}", links.len() + 1), e.get_attribute("name", None), "name")?;
                let what = format!("link '{}'", short(&name));
                if let Some(inertial) = single(&what, e, "inertial")? {
                    let what = format!("{what} <inertial>");
                    check_origin(&what, inertial, version)?;
                    let mass = required(&what, inertial, "mass")?;
                    check_numbers(&what, mass, "value", 1, true)?;
                    let inertia = required(&what, inertial, "inertia")?;
                    for entry in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"] {
                        check_numbers(&what, inertia, entry, 1, true)?;
                    }
                }
                links.push(name);
            }
            "joint" => {
                let name = check_name(&format!("<joint> #{}", joints.len() + 1), e.get_attribute("name", None), "name")?;
                let what = format!("joint '{}'", short(&name));
                let Some(type_name) = e.get_attribute("type", None) else {
                    return Err(Error::Urdf(format!("{what} has no type attribute")));
                };
                let Some(kind) = JOINT_TYPES.iter().find(|(n, _)| *n == type_name).map(|(_, k)| k.clone()) else {
                    return Err(Error::Urdf(format!(
                        "{what} has type '{}'; expected one of {}",
                        short(type_name),
                        JOINT_TYPES.map(|(n, _)| n).join(", ")
                    )));
                };
                let end = |tag: &str| -> Result<String> {
                    let el = required(&what, e, tag)?;
                    check_name(&format!("{what} <{tag}>"), el.get_attribute("link", None), "link")
                };
                let (parent, child) = (end("parent")?, end("child")?);
                check_origin(&what, e, version)?;
                if let Some(axis) = single(&what, e, "axis")? {
                    check_numbers(&what, axis, "xyz", 3, true)?;
                }
                let limit = single(&what, e, "limit")?;
                if let Some(limit) = limit {
                    for (attribute, required_before_1_2) in [("lower", false), ("upper", false), ("effort", true), ("velocity", true)] {
                        check_numbers(&what, limit, attribute, 1, required_before_1_2 && version < Version(1, 2))?;
                    }
                } else if matches!(kind, urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic) {
                    return Err(Error::Urdf(format!(
                        "{what} is {type_name} and has no <limit> element (URDF requires one for revolute and prismatic joints)"
                    )));
                }
                if let Some(mimic) = single(&what, e, "mimic")? {
                    check_name(&format!("{what} <mimic>"), mimic.get_attribute("joint", None), "joint")?;
                }
                for tag in ["calibration", "dynamics", "safety_controller"] {
                    single(&what, e, tag)?;
                }
                joints.push(JointSkeleton { name, kind, parent, child, has_limit: limit.is_some() });
            }
            _ => {}
        }
    }
    Ok(Skeleton { name, links, joints })
}

/// The kinematic tree: links by index, each with at most one parent joint, no cycle.
struct Tree<'a> {
    link_index: HashMap<&'a str, usize>,
    /// Per link: the joint it is the child of.
    parent_joint: Vec<Option<usize>>,
    /// Per link: the joints it is the parent of.
    children: Vec<Vec<usize>>,
    /// Per joint: parent and child link.
    joint_parent: Vec<usize>,
    joint_child: Vec<usize>,
}

impl<'a> Tree<'a> {
    fn new(s: &'a Skeleton) -> Result<Self> {
        let mut link_index = HashMap::with_capacity(s.links.len());
        for (i, l) in s.links.iter().enumerate() {
            if let Some(first) = link_index.insert(l.as_str(), i) {
                return Err(Error::Urdf(format!(
                    "link name '{}' is used by two links (<link> #{} and #{} among the links)",
                    short(l),
                    first + 1,
                    i + 1
                )));
            }
        }
        let mut joint_names = HashMap::with_capacity(s.joints.len());
        for (i, j) in s.joints.iter().enumerate() {
            if let Some(first) = joint_names.insert(j.name.as_str(), i) {
                return Err(Error::Urdf(format!(
                    "joint name '{}' is used by two joints (<joint> #{} and #{} among the joints)",
                    short(&j.name),
                    first + 1,
                    i + 1
                )));
            }
        }
        let n = s.links.len();
        let mut parent_joint: Vec<Option<usize>> = vec![None; n];
        let mut children = vec![Vec::new(); n];
        let (mut joint_parent, mut joint_child) = (Vec::with_capacity(s.joints.len()), Vec::with_capacity(s.joints.len()));
        for (ji, j) in s.joints.iter().enumerate() {
            let find = |end: &str| {
                link_index.get(end).copied().ok_or_else(|| {
                    Error::Urdf(format!("joint '{}' refers to link '{}', which the file does not define", short(&j.name), short(end)))
                })
            };
            let (p, c) = (find(&j.parent)?, find(&j.child)?);
            if p == c {
                return Err(Error::Urdf(format!("joint '{}' has link '{}' as both parent and child", short(&j.name), short(&j.parent))));
            }
            if let Some(other) = parent_joint[c] {
                return Err(Error::Urdf(format!(
                    "link '{}' is the child of more than one joint ('{}' and '{}'); a link has at most one parent joint",
                    short(&j.child),
                    short(&s.joints[other].name),
                    short(&j.name)
                )));
            }
            parent_joint[c] = Some(ji);
            children[p].push(ji);
            joint_parent.push(p);
            joint_child.push(c);
        }
        // Cycles: walk up from every link; each link is walked over once (0 new, 1 on this walk, 2 done).
        let mut state = vec![0u8; n];
        let mut walk = Vec::new();
        for start in 0..n {
            let mut l = start;
            while state[l] == 0 {
                state[l] = 1;
                walk.push(l);
                match parent_joint[l] {
                    Some(j) => l = joint_parent[j],
                    None => break,
                }
            }
            if state[l] == 1 && parent_joint[l].is_some() {
                // `l` is on this walk and has a parent: the walk came back to it. Each link of
                // `walk[at..]` is the child of the joint that hangs it from the next one.
                let at = walk.iter().position(|&w| w == l).unwrap_or(0);
                let cycle = &walk[at..];
                let links = listed(cycle.iter().map(|&c| s.links[c].as_str()));
                let joints = listed(cycle.iter().filter_map(|&c| parent_joint[c]).map(|j| s.joints[j].name.as_str()));
                return Err(Error::Urdf(format!(
                    "the joints form a cycle: each of the links {links} is the child of the next (the last of the first), through joints {joints}; URDF describes a tree"
                )));
            }
            for w in walk.drain(..) {
                state[w] = 2;
            }
        }
        Ok(Tree { link_index, parent_joint, children, joint_parent, joint_child })
    }
}

// ---------------------------------------------------------------------------------------------------
// Pass 3: the document urdf-rs reads, written from the checked tree.

fn write_escaped(out: &mut String, text: &str) {
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Attribute-value normalisation would turn these into spaces.
            c if (c as u32) < 0x20 => out.push_str(&format!("&#{};", c as u32)),
            c => out.push(c),
        }
    }
}

/// Writes element `e` with its plain (non-namespaced) attributes, sorted, and of its children
/// those that `keep` selects (by name, given the parent's name), recursively.
fn write_xml(e: &xml::Element, keep: &dyn Fn(&str, &str) -> bool, out: &mut String) {
    out.push('<');
    out.push_str(&e.name);
    let mut attributes: Vec<(&str, &str)> = e
        .attributes
        .iter()
        .filter(|((name, ns), _)| ns.is_none() && name != "xmlns")
        .map(|((name, _), value)| (name.as_str(), value.as_str()))
        .collect();
    attributes.sort_unstable();
    for (name, value) in attributes {
        out.push(' ');
        out.push_str(name);
        out.push_str("=\"");
        write_escaped(out, value);
        out.push('"');
    }
    let mut children = child_elements(e).filter(|c| keep(&e.name, &c.name)).peekable();
    if children.peek().is_none() {
        out.push_str("/>");
        return;
    }
    out.push('>');
    for c in children {
        write_xml(c, keep, out);
    }
    out.push_str("</");
    out.push_str(&e.name);
    out.push('>');
}

/// The part of a URDF the model is built from: links with their inertials, joints with their
/// origin, ends, axis, limit and mimic. (Visuals, collisions, materials, transmissions, Gazebo
/// extensions and text are not read.)
fn write_kinematic_urdf(root: &xml::Element, out: &mut String) {
    let keep = |parent: &str, child: &str| match parent {
        "robot" => matches!(child, "link" | "joint"),
        "link" => child == "inertial",
        "inertial" => matches!(child, "origin" | "mass" | "inertia"),
        "joint" => matches!(child, "origin" | "parent" | "child" | "axis" | "limit" | "mimic"),
        _ => false,
    };
    write_xml(root, &keep, out);
}
