//! Pass 2 of the URDF reader: the parsed tree (at most MAX_DEPTH deep: recursion over it is
//! bounded), checked before urdf-rs reads it.

use super::*;

pub(super) fn child_elements(e: &xml::Element) -> impl Iterator<Item = &xml::Element> {
    e.children.iter().filter_map(|c| match c {
        xml::Xml::ElementNode(c) => Some(c),
        _ => None,
    })
}

/// An XML name without a namespace prefix, as every URDF name is: a letter or `_`, then letters,
/// digits, `_`, `-`, `.`. (RustyXML accepts `<`, `=`, quotes and more in names, which another parser
/// would split differently.)
pub(super) fn is_plain_xml_name(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some(c) if c.is_alphabetic() || c == '_') && chars.all(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

pub(super) fn check_xml_names(e: &xml::Element) -> Result<()> {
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
pub(super) fn drop_identical_duplicate_origins(root: &mut xml::Element, notes: &mut Vec<String>) -> Result<()> {
    /// `within`: the enclosing link or joint (`<link name="…"> `), empty at the top.
    pub(super) fn walk(e: &mut xml::Element, within: &str, notes: &mut Vec<String>) -> Result<()> {
        let mut first: Option<HashMap<(String, Option<String>), String>> = None;
        let mut problem = None;
        let owner = format!("{within}<{} name=\"{}\">", e.name, short(e.get_attribute("name", None).unwrap_or("")));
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
        // Elements inside a link or joint are named with it (a link's collisions, its inertial).
        let inner = if matches!(e.name.as_str(), "link" | "joint") { format!("{owner} ") } else { within.to_string() };
        for c in &mut e.children {
            if let xml::Xml::ElementNode(c) = c {
                walk(c, &inner, notes)?;
            }
        }
        Ok(())
    }
    walk(root, "", notes)
}

/// What the checked tree says about the links and joints, to check urdf-rs's reading against.
pub(super) struct Skeleton {
    pub(super) name: String,
    pub(super) links: Vec<String>,
    /// Per link: the number of its `<collision>` elements.
    pub(super) collisions: Vec<usize>,
    pub(super) joints: Vec<JointSkeleton>,
}

pub(super) struct JointSkeleton {
    pub(super) name: String,
    pub(super) kind: urdf_rs::JointType,
    pub(super) parent: String,
    pub(super) child: String,
    pub(super) has_limit: bool,
}

impl Skeleton {
    /// urdf-rs (serde) also takes child elements for attributes: a `<name>` element could shadow
    /// the checked `name` attribute. Such a document is refused.
    pub(super) fn check_matches(&self, robot: &urdf_rs::Robot) -> Result<()> {
        let shadowed = |what: &str| Err(Error::Urdf(format!("malformed URDF: child elements of {what} shadow its attributes")));
        if robot.name != self.name {
            return shadowed("<robot>");
        }
        if robot.links.len() != self.links.len() || robot.joints.len() != self.joints.len() {
            return shadowed("<robot>");
        }
        for ((l, s), &collisions) in robot.links.iter().zip(&self.links).zip(&self.collisions) {
            if l.name != *s || l.collision.len() != collisions {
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
pub(super) struct Version(u32, u32);

pub(super) fn check_name(what: &str, value: Option<&str>, attribute: &str) -> Result<String> {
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
pub(super) fn single<'a>(what: &str, e: &'a xml::Element, name: &str) -> Result<Option<&'a xml::Element>> {
    at_most_one(what, e, name, "at most one")
}

pub(super) fn at_most_one<'a>(what: &str, e: &'a xml::Element, name: &str, expected: &str) -> Result<Option<&'a xml::Element>> {
    let mut found = child_elements(e).filter(|c| c.name == name);
    let first = found.next();
    let more = found.count();
    if more > 0 {
        return Err(Error::Urdf(format!("{what} has {} <{name}> elements, expected {expected}", more + 1)));
    }
    Ok(first)
}

/// The one child of `e` named `name`.
pub(super) fn required<'a>(what: &str, e: &'a xml::Element, name: &str) -> Result<&'a xml::Element> {
    at_most_one(what, e, name, "one")?.ok_or_else(|| Error::Urdf(format!("{what} has no <{name}> element")))
}

/// Checks that attribute `attribute` of `e`, if present (`required`: it must be), holds exactly
/// `count` finite numbers of magnitude at most [`MAX_MAGNITUDE`].
pub(super) fn check_numbers(what: &str, e: &xml::Element, attribute: &str, count: usize, required: bool) -> Result<Option<Vec<f64>>> {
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

pub(super) fn check_origin(what: &str, owner: &xml::Element, version: Version) -> Result<()> {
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

pub(super) const JOINT_TYPES: [(&str, urdf_rs::JointType); 7] = [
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
pub(super) fn check_urdf_tree(root: &xml::Element) -> Result<Skeleton> {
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
    let mut collisions = Vec::with_capacity(n_links);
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
                let mut count = 0;
                for c in child_elements(e).filter(|c| c.name == "collision") {
                    count += 1;
                    check_collision(&format!("{what} <collision> #{count}"), c, version)?;
                }
                collisions.push(count);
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
    Ok(Skeleton { name, links, collisions, joints })
}

/// A numeric attribute of a geometry element: its name, how many numbers, whether it is required.
type NumberAttribute = (&'static str, usize, bool);

/// The shapes a `<collision>`'s `<geometry>` may hold, with their numeric attributes.
pub(super) const GEOMETRIES: [(&str, &[NumberAttribute]); 5] = [
    ("box", &[("size", 3, true)]),
    ("cylinder", &[("radius", 1, true), ("length", 1, true)]),
    ("sphere", &[("radius", 1, true)]),
    ("mesh", &[("scale", 3, false)]),
    ("capsule", &[("radius", 1, true), ("length", 1, true)]),
];

/// Checks a `<collision>`: an optional name of at most [`MAX_NAME_BYTES`] bytes, at most one
/// `<origin>`, one `<geometry>` holding exactly one shape of [`GEOMETRIES`] with its numbers (a mesh
/// with a `filename`).
fn check_collision(what: &str, c: &xml::Element, version: Version) -> Result<()> {
    if let Some(name) = c.get_attribute("name", None) {
        if name.len() > MAX_NAME_BYTES {
            return Err(Error::Urdf(format!(
                "{what}: name '{}' is {} bytes long; at most {MAX_NAME_BYTES} (MAX_NAME_BYTES) are read",
                short(name),
                name.len()
            )));
        }
    }
    check_origin(what, c, version)?;
    let geometry = required(what, c, "geometry")?;
    let mut shapes = child_elements(geometry);
    let (Some(shape), None) = (shapes.next(), shapes.next()) else {
        return Err(Error::Urdf(format!("{what} <geometry> must hold exactly one shape element")));
    };
    let Some((_, numbers)) = GEOMETRIES.iter().find(|(n, _)| *n == shape.name) else {
        return Err(Error::Urdf(format!(
            "{what} <geometry> holds <{}>; expected one of {}",
            short(&shape.name),
            GEOMETRIES.map(|(n, _)| n).join(", ")
        )));
    };
    for &(attribute, count, needed) in numbers.iter() {
        check_numbers(what, shape, attribute, count, needed)?;
    }
    if shape.name == "mesh" {
        check_name(&format!("{what} <mesh>"), shape.get_attribute("filename", None), "filename")?;
    }
    Ok(())
}

/// The kinematic tree: links by index, each with at most one parent joint, no cycle.
pub(super) struct Tree<'a> {
    pub(super) link_index: HashMap<&'a str, usize>,
    /// Per link: the joint it is the child of.
    pub(super) parent_joint: Vec<Option<usize>>,
    /// Per link: the joints it is the parent of.
    pub(super) children: Vec<Vec<usize>>,
    /// Per joint: parent and child link.
    pub(super) joint_parent: Vec<usize>,
    pub(super) joint_child: Vec<usize>,
}

impl<'a> Tree<'a> {
    pub(super) fn new(s: &'a Skeleton) -> Result<Self> {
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
